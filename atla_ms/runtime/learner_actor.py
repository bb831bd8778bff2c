"""The learner actor: a :class:`~atla_ms.learners.learner.Learner` served by Ray, plus
weight publishing, and the driver's blocking handle to it.

Ray serves every public method of an actor class, inherited ones included, so
:class:`LearnerActor` subclasses the Learner and adds only what a remote learner needs:
``publish`` (one ``ray.put`` per weights version), ``rebuild`` (a fresh learner in the same
process) and getters for what the Learner keeps as attributes.
"""

from __future__ import annotations

import inspect
import uuid

import ray
import torch

from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.buffers import ReplayBuffer
from atla_ms.learners.learner import Learner, LearnerSpec, Mode


class LearnerActor(Learner):
    def __init__(
        self,
        spec: LearnerSpec,
        mode: Mode,
        sac_state: dict | None = None,
        adaptation: AdaptationOptions = AdaptationOptions(),
        prior: ReplayBuffer | None = None,
        threads: int = 1,
    ):
        torch.set_num_threads(threads)  # this actor's own process
        super().__init__(spec, mode, sac_state, adaptation, prior)

    def rebuild(
        self,
        spec: LearnerSpec,
        mode: Mode,
        sac_state: dict | None = None,
        adaptation: AdaptationOptions = AdaptationOptions(),
        prior: ReplayBuffer | None = None,
    ) -> None:
        """A fresh learner in this same process (adaptation jobs reuse their actor: a new
        process per job would cost its start-up, about as long as a short job)."""
        Learner.__init__(self, spec, mode, sac_state, adaptation, prior)

    def get_updates(self) -> int:
        return self.updates

    def get_version(self) -> int:
        return self.version

    def publish(self) -> tuple[int, list]:
        """The weights into the object store; the ref travels inside a list so that Ray passes
        it on instead of resolving it."""
        version, flat = self.weights()
        self._latest = ray.put(flat)  # the owner keeps the newest version alive for workers that fetch late
        return version, [self._latest]


#: What the driver may call through a :class:`LearnerHandle`: the actor's public methods.
SERVED = frozenset(name for name, _ in inspect.getmembers(LearnerActor, inspect.isfunction) if not name.startswith("_"))


class LearnerHandle:
    """The learner actor behind the Learner's interface, with blocking calls (the driver's
    loop is sequential), and the published weights of its current version."""

    def __init__(self, actor):
        self.actor = actor
        self.lineage = uuid.uuid4().hex[:12]
        """Tags this learner's weight versions: workers serve many learners (one per
        adaptation), and version 3 of one is not version 3 of another."""
        self._published: tuple[tuple[str, int], object] | None = None

    def __getattr__(self, name: str):
        if name not in SERVED:
            raise AttributeError(f"the learner actor has no method {name!r}")
        method = getattr(self.actor, name)
        return lambda *args, **kwargs: ray.get(method.remote(*args, **kwargs))

    @property
    def updates(self) -> int:
        return ray.get(self.actor.get_updates.remote())

    def published(self) -> tuple[tuple[str, int], list]:
        """The current weights' (lineage, version) and object ref, published at most once per version."""
        version = (self.lineage, ray.get(self.actor.get_version.remote()))
        if self._published is None or self._published[0] != version:
            number, ref = ray.get(self.actor.publish.remote())
            self._published = ((self.lineage, number), ref)
        return self._published
