"""Training budgets: how much an experiment trains each run and how it adapts and evaluates
it, by name (``atla-ms experiment --budget``). One typed record per budget, so a budget's
meaning is read in one place: the experiment's train config and protocol, its report's
preamble and the budget sweep's transitions all come from here."""

from __future__ import annotations

from dataclasses import dataclass, replace

from atla_ms.choices import Budget, options
from atla_ms.errors import UserError


@dataclass(frozen=True)
class BudgetSpec:
    """One budget: the training run's size and its adaptation protocol's."""

    iterations: int
    """Meta iterations (a baseline trains as many collections as a meta run)."""
    episodes_per_collect: int
    base_iterations: int
    """B: collections (and base updates) per meta iteration."""
    adapt_iterations: int
    """B_nu: adaptation rounds per test tool."""
    adapt_episodes: int
    """Exploration episodes per adaptation round."""
    eval_episodes: int
    """K: deterministic evaluation episodes per evaluation point."""
    eval_every: int
    """Rounds between evaluation points."""
    base_init_transitions: int
    """Meta transitions a fresh base buffer starts with (Alg. 1, line 3)."""
    running_average: int
    """Episodes per training tool of the running average that picks best.pt."""

    @property
    def training_episodes(self) -> int:
        """Episodes a run of this budget trains on: meta iterations x B x episodes per collection."""
        return self.iterations * self.base_iterations * self.episodes_per_collect

    def transitions(self, task: str) -> int:
        """Environment transitions a run of this budget trains on (the baselines collect as many)."""
        from atla_ms.tasks import TASKS

        return self.training_episodes * TASKS[task][1].horizon


# medium's split, which large shares (the budgets below say why)
_MEDIUM = BudgetSpec(
    iterations=67, episodes_per_collect=10, base_iterations=5, adapt_iterations=10, adapt_episodes=20,
    eval_episodes=40, eval_every=5, base_init_transitions=500, running_average=50,
)  # fmt: skip

#: ``medium`` is 1/30 of the paper's transitions (3,350 episodes: 84k transitions on push
#: and lift, 134k on sweep and hammer), split as the pilot in docs/results/history.md chose (67
#: iterations of 10-episode collections beat 333 of 2-episode ones at equal data). It
#: scales the base buffer's start with the episodes per collection (1000 x episodes / 20),
#: so that the inner loop's share of own-tool samples is the paper's (about 23% of a batch
#: after the first collection, 50% after the fifth), and its running average spans one visit
#: of a tool (B x episodes; ``paper`` follows the same rule, 100). ``large`` is 1/10 of the
#: paper's transitions (10,000 episodes: 250k transitions on push and lift, 400k on sweep and
#: hammer) with ``medium``'s split, only three times the meta iterations (200), so that the
#: two differ in data alone, up to the buffers: the baselines' replay (100k transitions)
#: holds all of a ``medium`` run's data but 40% of a ``large`` push run's. ``quick`` and
#: ``small`` keep the first cut's 1000 and 10 (their published results used them): there 3%
#: to 14% of a batch is the tool's own. Adaptation rounds are the paper's, 20 episodes, from
#: ``medium`` up: in 2-episode rounds no adaptation variant learned, and the default did not
#: gain even with the paper's data in 100 of them (docs/results/findings.md); ``quick`` and
#: ``small`` keep 2 (their published results used them), while the quickstart, which trains at
#: ``quick``, adapts in the paper's rounds (findings, section 15).
BUDGETS: dict[str, BudgetSpec] = {
    "tiny": BudgetSpec(
        iterations=2, episodes_per_collect=1, base_iterations=2, adapt_iterations=2, adapt_episodes=1,
        eval_episodes=2, eval_every=1, base_init_transitions=1000, running_average=10,
    ),
    "quick": BudgetSpec(
        iterations=30, episodes_per_collect=2, base_iterations=5, adapt_iterations=10, adapt_episodes=2,
        eval_episodes=40, eval_every=5, base_init_transitions=1000, running_average=10,
    ),
    "small": BudgetSpec(
        iterations=100, episodes_per_collect=2, base_iterations=5, adapt_iterations=10, adapt_episodes=2,
        eval_episodes=40, eval_every=5, base_init_transitions=1000, running_average=10,
    ),
    "medium": _MEDIUM,
    "large": replace(_MEDIUM, iterations=200),
    "paper": BudgetSpec(
        iterations=1000, episodes_per_collect=20, base_iterations=5, adapt_iterations=10, adapt_episodes=20,
        eval_episodes=40, eval_every=5, base_init_transitions=1000, running_average=100,
    ),
}  # fmt: skip

assert options(Budget) == tuple(BUDGETS), "choices.py lists them"


def get_budget(name: str) -> BudgetSpec:
    """The budget called ``name``, or a one-line error naming the budgets there are."""
    if name not in BUDGETS:
        raise UserError(f"unknown budget {name!r}: choose one of {', '.join(BUDGETS)}")
    return BUDGETS[name]
