"""Learners: SAC learns, exact Reptile steps, Alg. 1 sequencing, buffers and mixing, the
gradient contract, every method end to end with bit-exact checkpoints, resume, bad input."""

from __future__ import annotations

import copy
import shutil
from dataclasses import replace

import numpy as np
import pytest
import torch

from atla_ms.learners import METHODS, Learner, Mode, Run, TrainConfig, adapt, start_trainer
from atla_ms.learners.buffers import Episode, NonFiniteError, ReplayBuffer, sample_mixed
from atla_ms.learners.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from atla_ms.learners.networks import ObsSpec
from atla_ms.learners.reptile import Reptile, ReptileConfig, updates_for
from atla_ms.learners.rollout import make_collection_env
from atla_ms.learners.sac import SAC, SACConfig

TOOLS = ["hammer", "wrench", "spatula"]


def episode(
    length: int = 5, state_dim: int = 3, tool: str = "t", language: int = -1, value: float = 0.0, action_dim: int = 2
) -> Episode:
    return Episode(
        obs={"state": np.full((length + 1, state_dim), value, np.float32)},
        actions=np.zeros((length, action_dim), np.float32),
        rewards=np.ones(length, np.float32),
        terminated=np.zeros(length, bool),
        truncated=np.r_[np.zeros(length - 1, bool), True],
        language=np.full(length, language, np.int64),
        tool=tool,
    )


# --- SAC learns ------------------------------------------------------------------------------


class PointMass:
    """A 1-D point that should be driven to the origin: reward -|x|, 20 steps."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def reset(self):
        self.t, self.x = 0, float(self.rng.uniform(-1, 1))
        return np.array([self.x], np.float32)

    def step(self, action: float):
        self.x = float(np.clip(self.x + 0.25 * float(action), -1.5, 1.5))
        self.t += 1
        return np.array([self.x], np.float32), -abs(self.x), self.t >= 20


def run_point_mass(act, env: PointMass, episodes: int) -> list[Episode]:
    out = []
    for _ in range(episodes):
        frames, actions, rewards = [env.reset()], [], []
        done = False
        while not done:
            a = np.asarray(act(frames[-1]), np.float32).reshape(1)
            obs, r, done = env.step(a[0])
            frames.append(obs)
            actions.append(a)
            rewards.append(r)
        n = len(actions)
        out.append(
            Episode(
                {"state": np.stack(frames)},
                np.stack(actions),
                np.array(rewards, np.float32),
                np.zeros(n, bool),
                np.r_[np.zeros(n - 1, bool), True],
                np.full(n, -1, np.int64),
            )
        )
    return out


def test_sac_learns_a_point_mass_task():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    sac = SAC(ObsSpec("state", state_dim=1), 1, None, SACConfig(batch_size=64, lr=1e-3, gamma=0.9))
    buffer = ReplayBuffer()
    env = PointMass(0)
    random_returns = [e.episode_return for e in run_point_mass(lambda o: rng.uniform(-1, 1, 1), PointMass(1), 20)]
    for _ in range(30):
        for e in run_point_mass(lambda o: sac.act({"state": o}, -1), env, 1):
            buffer.add(e)
        for _ in range(40):
            sac.update(sample_mixed(buffer, None, 64, 0.0, rng))
    learned = [
        e.episode_return
        for e in run_point_mass(lambda o: sac.act({"state": o}, -1, deterministic=True), PointMass(1), 20)
    ]
    assert np.mean(learned) > np.mean(random_returns) + 4.0, (np.mean(learned), np.mean(random_returns))


def test_a_loaded_state_is_never_changed_by_later_updates():
    """One trained state seeds many adaptations: updating a SAC loaded from it must not write
    through into it (torch optimizers keep the very tensors they are loaded with)."""
    rng = np.random.default_rng(0)
    trained = SAC(ObsSpec("state", state_dim=1), 1, None, SACConfig(batch_size=16))
    buffer = ReplayBuffer()
    for e in run_point_mass(lambda o: rng.uniform(-1, 1, 1), PointMass(0), 2):
        buffer.add(e)
    trained.update(sample_mixed(buffer, None, 16, 0.0, rng))
    state = trained.state_dict()
    snapshot = copy.deepcopy(state)
    adapted = SAC(ObsSpec("state", state_dim=1), 1, None, SACConfig(batch_size=16))
    adapted.load_state_dict(state)
    for _ in range(3):
        adapted.update(sample_mixed(buffer, None, 16, 0.0, rng))
    for opt in ("critic_opt", "actor_opt"):
        for index, values in snapshot[opt]["state"].items():
            for key, value in values.items():
                assert torch.equal(value, state[opt]["state"][index][key]), f"{opt} {key} changed"
    for name, value in snapshot["critic"].items():
        assert torch.equal(value, state["critic"][name])


# --- Reptile ---------------------------------------------------------------------------------


def _toy_reptile(optimizer: str, lr: float) -> tuple[Reptile, list[torch.nn.Parameter]]:
    sac = SAC(ObsSpec("state", state_dim=2), 1, None, SACConfig(hidden=4))
    reptile = Reptile(sac, ReptileConfig(meta_optimizer=optimizer, meta_lr=lr))
    with torch.no_grad():
        for p in reptile.params:
            p.fill_(1.0)
    return reptile, reptile.params


@pytest.mark.parametrize("optimizer,lr,expected", [("sgd", 0.5, 2.0), ("sgd", 1.0, 3.0), ("adam", 0.1, 1.1)])
def test_reptile_step_is_exact(optimizer, lr, expected):
    """theta = 1, theta' = 3. SGD: theta + lr (theta' - theta). Adam's first step moves
    theta by lr * sign(theta' - theta) (m_hat / sqrt(v_hat) = -1 for g = -2)."""
    reptile, params = _toy_reptile(optimizer, lr)
    reptile.begin_adaptation()
    with torch.no_grad():
        for p in params:
            p.fill_(3.0)
    reptile.meta_update()
    for p in params:
        assert torch.allclose(p, torch.full_like(p, expected), atol=1e-6), (optimizer, float(p.flatten()[0]))
    for target, online in (
        (reptile.sac.target_critic, reptile.sac.critic),
        (reptile.sac.target_encoder, reptile.sac.policy.encoder),
    ):
        for t, o in zip(target.parameters(), online.parameters()):
            assert torch.equal(t, o), "targets follow the meta parameters"


def test_alg1_sequencing_on_a_real_task(tmp_path):
    """One meta iteration, M = 2, B = 3: collection only at m = 1, M x B base updates, M meta steps."""
    cfg = TrainConfig(
        method="at",
        iterations=1,
        episodes_per_collect=1,
        tools=TOOLS,
        base_iterations=3,
        reptile=ReptileConfig(meta_updates=2),
        save_buffers=False,
    )
    trainer = start_trainer(Run.create(cfg, tmp_path / "run", progress=False), progress=False)
    try:
        trainer.train()
        assert trainer.episodes == 3, "episodes collected at m = 1 only"
        assert trainer.learner.reptile.meta_steps == 2
        assert trainer.learner.sac.updates == 2 * 3 * updates_for(25, 16, 128), (
            "the second pass repeats the update counts"
        )
        assert len(trainer.learner.reptile.meta_buffer) == 3 * 25, "the base episodes joined the meta buffer"
        assert len(trainer.learner.reptile.meta_buffer.episodes) == 3
    finally:
        trainer.close()


def test_meta_buffer_capacity_and_base_reset():
    reptile, _ = _toy_reptile("sgd", 0.1)
    reptile.meta_buffer = ReplayBuffer(capacity=30)
    for i in range(4):
        reptile.begin_tool()
        reptile.add_episodes([episode(10, state_dim=2, value=i)])
        reptile.end_tool()
    assert len(reptile.meta_buffer) == 30 and [e.obs["state"][0, 0] for e in reptile.meta_buffer.episodes] == [1, 2, 3]
    reptile.begin_tool()
    assert 0 < len(reptile.base_buffer) <= 30 + 10, "base buffer starts from meta samples"
    reptile.end_tool()
    assert len(reptile.meta_buffer) == 30, "copied meta samples are not added back"


def test_mixing_ratio_and_no_meta_samples_at_test_time():
    rng = np.random.default_rng(0)
    base, meta = ReplayBuffer(), ReplayBuffer()
    for _ in range(5):
        base.add(episode(value=0.0))
        meta.add(episode(value=1.0))
    batch = sample_mixed(base, meta, 1000, 0.3, rng)
    assert batch.from_meta.mean() == pytest.approx(0.3, abs=0.005)
    assert np.array_equal(batch.obs["state"][:, 0] == 1.0, batch.from_meta)
    test_time = sample_mixed(base, None, 1000, 0.3, rng)
    assert not test_time.from_meta.any() and (test_time.obs["state"] == 0).all()
    assert not sample_mixed(base, meta, 100, 0.0, rng).from_meta.any()


def test_buffer_stores_each_frame_once_and_next_obs_is_the_next_frame():
    buffer = ReplayBuffer()
    e = episode(4)
    e.obs["state"] = np.arange(5, dtype=np.float32)[:, None].repeat(3, 1)
    buffer.add(e)
    batch = buffer.gather([0, 3])
    assert batch["obs"]["state"][:, 0].tolist() == [0, 3] and batch["next_obs"]["state"][:, 0].tolist() == [1, 4]
    assert buffer.nbytes() == e.nbytes() and e.obs["state"].shape[0] == len(e) + 1


def test_a_batch_holds_exactly_the_sampled_transitions_with_images_and_after_eviction():
    rng = np.random.default_rng(0)
    buffer = ReplayBuffer(capacity=40)

    def add(length, language):
        e = episode(length, language=language, action_dim=2)
        e.obs = {
            "rgb": rng.integers(0, 255, (length + 1, 3, 4, 4), dtype=np.uint8),
            "state": rng.standard_normal((length + 1, 3)).astype(np.float32),
        }
        e.actions, e.rewards = rng.standard_normal((length, 2)).astype(np.float32), rng.standard_normal(length)
        e.terminated = rng.random(length) < 0.2
        buffer.add(e)

    def check():
        live = [(e, t) for e in buffer.episodes for t in range(len(e))]
        assert len(live) == len(buffer) <= 40
        flat = buffer.sample_indices(64, rng)
        batch = buffer.gather(flat)
        assert list(batch["obs"]) == list(batch["next_obs"]) == ["rgb", "state"]
        for row, i in enumerate(flat):
            e, t = live[i]
            for k in ("rgb", "state"):
                assert np.array_equal(batch["obs"][k][row], e.obs[k][t])
                assert np.array_equal(batch["next_obs"][k][row], e.obs[k][t + 1])
            assert np.array_equal(batch["actions"][row], e.actions[t]) and batch["language"][row] == e.language[t]
            assert batch["rewards"][row] == np.float32(e.rewards[t]) and batch["terminated"][row] == e.terminated[t]
        assert batch["obs"]["rgb"].dtype == np.uint8 and batch["obs"]["state"].dtype == np.float32
        assert batch["actions"].dtype == batch["rewards"].dtype == batch["terminated"].dtype == np.float32
        assert batch["language"].dtype == np.int64

    for i, length in enumerate([7, 12, 5]):
        add(length, i)
    check()  # the packed arrays are built here ...
    for i, length in enumerate([9, 15, 3, 11], start=3):
        add(length, i)  # ... and go stale here: the first episodes are evicted
    assert buffer.episodes[0].language[0] > 0
    check()
    buffer.clear()
    for i, length in enumerate([4, 6], start=7):
        add(length, i)
    check()
    with pytest.raises(TypeError, match="1-d array of flat transition indices"):
        buffer.gather([(0, 1), (1, 2)])


# --- gradient contract -----------------------------------------------------------------------


def test_actor_update_leaves_encoder_and_language_head_alone():
    torch.manual_seed(0)
    embeddings = np.random.default_rng(0).standard_normal((4, 16)).astype(np.float32)
    sac = SAC(ObsSpec("state", state_dim=3), 2, embeddings, SACConfig(batch_size=8))
    buffer = ReplayBuffer()
    for i in range(3):
        buffer.add(episode(6, language=i, value=0.1 * i))
    batch = sample_mixed(buffer, None, 8, 0.0, np.random.default_rng(0))

    def snapshot(module):
        return [p.detach().clone() for p in module.parameters()]

    encoder, language, actor = sac.policy.encoder.obs, sac.policy.encoder.language, sac.policy.actor
    before = snapshot(encoder), snapshot(language), snapshot(actor)
    features, _ = sac.critic_step(batch)
    after_critic = snapshot(encoder), snapshot(language), snapshot(actor)
    assert any(not torch.equal(a, b) for a, b in zip(before[0], after_critic[0])), "critic loss trains the encoder"
    assert any(not torch.equal(a, b) for a, b in zip(before[1], after_critic[1])), (
        "critic loss trains the language head"
    )
    assert all(torch.equal(a, b) for a, b in zip(before[2], after_critic[2]))
    critic_grads = [p.grad.clone() for p in sac.critic.parameters()]
    sac.actor_step(features)
    assert all(torch.equal(g, p.grad) for g, p in zip(critic_grads, sac.critic.parameters())), (
        "the actor step computes no gradients of the critic's weights (they would be thrown away)"
    )
    assert all(p.requires_grad for p in sac.critic.parameters()), "and leaves the critic trainable"
    after_actor = snapshot(encoder), snapshot(language), snapshot(actor)
    assert all(torch.equal(a, b) for a, b in zip(after_critic[0], after_actor[0])), (
        "actor loss must not touch the encoder"
    )
    assert all(torch.equal(a, b) for a, b in zip(after_critic[1], after_actor[1])), (
        "actor loss must not touch the language head"
    )
    assert any(not torch.equal(a, b) for a, b in zip(after_critic[2], after_actor[2]))


# --- every method end to end -----------------------------------------------------------------


@pytest.mark.parametrize("method", list(METHODS))
def test_method_trains_and_checkpoint_reproduces_actions(tmp_path, method):
    cfg = TrainConfig(
        method=method,
        iterations=1,
        episodes_per_collect=1,
        tools=TOOLS,
        descriptions_per_tool=4,
        base_iterations=2,
        save_buffers=False,
    )
    run = Run.create(cfg, tmp_path / method, progress=False)
    trainer = start_trainer(run, progress=False)
    env = make_collection_env("push", "state", ["crowbar"])
    try:
        trainer.train()
        assert trainer.transitions == 2 * 25, "one meta iteration and its multi-task match collect the same"
        assert (tmp_path / method / "metrics.csv").read_text().count("\n") == 2
        state = load_checkpoint(run.last_checkpoint, expect=run.identity)
        clone = SAC(run.spec, run.action_dim, run.embeddings, trainer.learner.sac.config)
        clone.load_state_dict(state["learner"]["sac"])
        obs = {"state": np.random.default_rng(0).standard_normal(run.spec.state_dim).astype(np.float32)}
        row = -1 if run.table is None else int(run.table.rows("hammer")[0])
        assert np.array_equal(
            clone.act(obs, row, deterministic=True), trainer.learner.sac.act(obs, row, deterministic=True)
        )
        torch.manual_seed(7)
        a = clone.act(obs, row)
        torch.manual_seed(7)
        assert np.array_equal(a, trainer.learner.sac.act(obs, row)), "stochastic actions too, given the same seed"
        before = trainer.learner.sac.policy.flat_weights()
        trained = run.trained_sac_state()
        result = adapt(run, trained, "crowbar", env, iterations=2, keep_state=True)
        assert len(result.returns) == 2 and result.best >= result.final and result.transitions == 2 * 25
        assert result.sac_state["updates"] == trained["updates"] + 2 * updates_for(25, 16, 128), (
            "the replay ratio's updates per round"
        )
        assert np.array_equal(before, trainer.learner.sac.policy.flat_weights()), (
            "adaptation leaves the run's own networks alone"
        )
    finally:
        env.close()
        trainer.close()


#: Parameter counts on state push, total (policy part), as docs/learners.md gives them.
PARAMETERS = {
    "atla": (205_704, 105_350),
    "at-tinyla": (172_936, 72_582),
    "at": (107_272, 39_686),
    "at-xl": (307_208, 106_502),
    "sac-la": (205_704, 105_350),
    "sac": (107_272, 39_686),
}


@pytest.mark.parametrize("method", list(METHODS))
def test_parameter_counts_are_those_the_docs_give(tmp_path, method):
    run = Run.build(TrainConfig(method=method, tools=("hammer",), descriptions_per_tool=4), tmp_path, progress=False)
    spec = run.learner_spec()
    counts = Learner(spec, spec.training_mode).parameter_counts()
    assert (counts["total"], counts["policy"]) == PARAMETERS[method]
    assert run.config.sac.hidden == METHODS[method].hidden, "config.json records the width that ran"


def test_a_step_of_another_mode_is_refused_by_name(tmp_path):
    run = Run.build(TrainConfig(method="sac", tools=("hammer",)), tmp_path, progress=False)
    learner = Learner(run.learner_spec(), Mode.MULTITASK)
    with pytest.raises(RuntimeError, match=r"begin_tool\(\) is a meta step; this learner is in multi-task mode"):
        learner.begin_tool()
    with pytest.raises(ValueError, match="trains in multi-task mode, not meta"):
        Learner(run.learner_spec(), Mode.META)
    with pytest.raises(ValueError, match="needs the trained sac_state"):
        Learner(run.learner_spec(), Mode.ADAPTING)


def test_building_a_learner_leaves_the_global_torch_state_alone(tmp_path):
    run = Run.build(TrainConfig(method="at", tools=("hammer",)), tmp_path, progress=False)
    threads, rng = torch.get_num_threads(), torch.get_rng_state()
    a = Learner(run.learner_spec(seed=3), Mode.META)
    b = Learner(run.learner_spec(seed=3), Mode.META)
    assert torch.equal(torch.get_rng_state(), rng) and torch.get_num_threads() == threads
    assert np.array_equal(a.weights()[1], b.weights()[1]), "same seed, same weights"
    assert not np.array_equal(a.weights()[1], Learner(run.learner_spec(seed=4), Mode.META).weights()[1])


def _numbered_episode(number: int, steps: int = 4) -> Episode:
    frames = np.full((steps + 1, 3), number, np.float32)
    zeros = np.zeros(steps, np.float32)
    return Episode(
        {"state": frames},
        np.zeros((steps, 2), np.float32),
        zeros + number,
        zeros,
        zeros,
        zeros.astype(np.int64),
        f"t{number}",
    )


def test_buffer_store_writes_only_new_episodes_and_drops_evicted_ones(tmp_path):
    from atla_ms.learners.buffer_store import BufferStore

    store, buffer = BufferStore(tmp_path / "buffer"), ReplayBuffer(capacity=12)  # 3 episodes of 4
    manifest, written = None, []
    for number in range(7):
        buffer.add(_numbered_episode(number))
        if number % 2 == 0:
            manifest = store.save(buffer, manifest)
            store.commit(manifest)
            written.append(manifest["segments"][-1]["end"] - manifest["segments"][-1]["start"])
    assert written == [1, 2, 2, 2], "each save writes only what was added since the last"
    files = sorted(p.name[:29] for p in (tmp_path / "buffer").glob("episodes-*.npz"))
    assert files == ["episodes-000000003-000000005-", "episodes-000000005-000000007-"], "evicted segments go"
    restored = store.load(ReplayBuffer(capacity=12))
    assert [e.tool for e in restored.episodes] == ["t4", "t5", "t6"] and restored.added == 7
    rng_a, rng_b = np.random.default_rng(0), np.random.default_rng(0)
    a, b = sample_mixed(buffer, None, 8, 0.0, rng_a), sample_mixed(restored, None, 8, 0.0, rng_b)
    assert np.array_equal(a.obs["state"], b.obs["state"]) and np.array_equal(a.rewards, b.rewards)


def test_interrupted_buffer_save_leaves_the_last_checkpoint_readable(tmp_path, monkeypatch):
    from atla_ms.learners import buffer_store

    store, buffer = buffer_store.BufferStore(tmp_path / "buffer"), ReplayBuffer()
    buffer.add(_numbered_episode(0))
    committed = store.save(buffer)
    store.commit(committed)
    buffer.add(_numbered_episode(1))
    orphan = store.save(buffer, committed)  # its checkpoint was never written: not committed
    assert [e.tool for e in store.load(ReplayBuffer()).episodes] == ["t0"]
    assert [e.tool for e in store.load(ReplayBuffer(), committed).episodes] == ["t0"]

    def crash(path, episodes):
        raise KeyboardInterrupt

    monkeypatch.setattr(buffer_store, "write_episodes", crash)
    with pytest.raises(KeyboardInterrupt):
        store.save(buffer, committed)
    monkeypatch.undo()
    buffer.add(_numbered_episode(2))
    store.commit(store.save(buffer, committed))
    assert not (tmp_path / "buffer" / orphan["segments"][-1]["file"]).exists(), "the dead save's segment is gone"
    assert [e.tool for e in store.load(ReplayBuffer()).episodes] == ["t0", "t1", "t2"]
    (tmp_path / "buffer" / "manifest.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="manifest.json is damaged"):
        store.load(ReplayBuffer())
    with pytest.raises(CheckpointError, match="manifest of .* is damaged"):
        store.load(ReplayBuffer(), {"added": 1, "live": 1, "segments": [{"file": "x"}]})


def test_first_cut_buffer_file_still_loads(tmp_path):
    from atla_ms.learners.buffer_store import write_episodes
    from atla_ms.learners.checkpoint import load_legacy_buffer

    write_episodes(tmp_path / "buffer.npz", [_numbered_episode(0), _numbered_episode(1)])
    buffer = load_legacy_buffer(tmp_path / "buffer.npz", ReplayBuffer())
    assert [e.tool for e in buffer.episodes] == ["t0", "t1"] and len(buffer) == 8


def test_a_run_keeps_the_physics_it_was_trained_with(tmp_path, capsys):
    """config.json records the task's physics rate; one written before it did ran at 100 Hz,
    and opening it builds 100 Hz envs (push itself now runs at 50)."""
    import json

    cfg = TrainConfig(method="sac", iterations=1, tools=TOOLS, base_iterations=1)
    run = Run.create(cfg, tmp_path / "run", progress=False)
    assert run.config.sim_freq == 50 and json.loads((tmp_path / "run" / "config.json").read_text())["sim_freq"] == 50
    config = json.loads((tmp_path / "run" / "config.json").read_text())
    del config["sim_freq"]
    (tmp_path / "run" / "config.json").write_text(json.dumps(config))
    old = Run.open(tmp_path / "run")
    assert old.config.sim_freq == 100 and "simulates push at 100 Hz, as it was trained" in capsys.readouterr().err
    trainer = start_trainer(old, progress=False)
    try:
        assert trainer.collector.env.unwrapped.sim_freq == 100
    finally:
        trainer.close()


def test_a_checkpoint_that_names_no_buffer_resumes_with_the_folders_committed_one(tmp_path):
    """last.pt files written before they carried the buffer manifest: manifest.json is used."""
    cfg = TrainConfig(method="atla", iterations=1, episodes_per_collect=1, tools=TOOLS, base_iterations=1)
    first = start_trainer(Run.create(cfg, tmp_path / "run", progress=False), progress=False)
    first.train()
    first.close()
    saved = len(first.learner.reptile.meta_buffer)
    state = load_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")
    del state["buffer"]
    save_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt", {k: v for k, v in state.items() if k != "format"})
    resumed = start_trainer(Run.open(tmp_path / "run"), resume=True, progress=False)
    try:
        assert saved > 0 and len(resumed.learner.reptile.meta_buffer) == saved
        assert resumed.buffer_manifest is not None and resumed.buffer_manifest["live"] > 0
    finally:
        resumed.close()


def test_best_checkpoint_by_deterministic_episodes_on_the_training_tools(tmp_path):
    """With score_episodes, best.pt is kept by the mean return of deterministic episodes from
    common starts on each training tool, scored every score_every iterations and at the last:
    the score is logged on those rows, and the weights best.pt holds score what it recorded."""
    import csv

    from atla_ms.errors import ConfigError
    from atla_ms.learners.adaptation import EvaluationPlan
    from atla_ms.learners.checkpoint import load_checkpoint
    from atla_ms.learners.local_adaptation import sac_from_state

    cfg = TrainConfig(
        method="sac", iterations=3, episodes_per_collect=1, tools=TOOLS, base_iterations=1,
        score_episodes=2, score_every=2, save_buffers=False,
    )  # fmt: skip
    run = Run.create(cfg, tmp_path / "run", progress=False)
    trainer = start_trainer(run, progress=False)
    trainer.train()
    trainer.close()
    with open(tmp_path / "run" / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    scores = {int(r["iteration"]): float(r["train/checkpoint_score"]) for r in rows if r["train/checkpoint_score"]}
    assert sorted(scores) == [2, 3], "every score_every iterations, and at the last"
    best = load_checkpoint(run.best_checkpoint)
    first_best = min(i for i, v in scores.items() if v == max(scores.values()))
    assert best["counters"]["best"] == pytest.approx(max(scores.values()), rel=1e-5)  # the CSV keeps 6 digits
    assert best["counters"]["iteration"] == first_best
    sac = sac_from_state(run, best["learner"]["sac"])
    env = run.collection_env(TOOLS)
    try:
        collector = run.collector(env, sac)
        plan = EvaluationPlan(episodes=2)
        again = np.mean([np.mean([r for r, _ in collector.evaluate(t, plan.starts(t))]) for t in TOOLS])
    finally:
        env.close()
    assert again == pytest.approx(best["counters"]["best"], abs=1e-6), "best.pt holds the weights that were scored"
    with pytest.raises(ConfigError, match="score_episodes must be 0 or more"):
        TrainConfig(score_episodes=-1)


def test_a_run_gives_back_the_replay_it_saved(tmp_path):
    """Run.saved_replay (analyses of what training saw, adaptation variants that replay it)."""
    cfg = TrainConfig(method="sac", iterations=1, episodes_per_collect=2, tools=TOOLS, base_iterations=1)
    trainer = start_trainer(Run.create(cfg, tmp_path / "run", progress=False), progress=False)
    trainer.train()
    trainer.close()
    replay = Run.open(tmp_path / "run").saved_replay()
    trained = trainer.learner.buffer
    assert len(replay) == len(trained) > 0 and [e.tool for e in replay.episodes] == [e.tool for e in trained.episodes]
    assert all(np.array_equal(a.rewards, b.rewards) for a, b in zip(replay.episodes, trained.episodes))
    run = Run.open(tmp_path / "run")
    shutil.rmtree(run.buffer_path)  # as a run trained with save_buffers off
    assert len(run.saved_replay()) == 0, "no saved replay: an empty one, for the caller to report"


def test_resume_continues_exactly(tmp_path):
    cfg = TrainConfig(method="sac", iterations=2, episodes_per_collect=1, tools=TOOLS, base_iterations=1)
    straight = start_trainer(Run.create(cfg, tmp_path / "straight", progress=False), progress=False)
    straight.train()
    straight.close()
    first = start_trainer(Run.create(cfg, tmp_path / "resumed", progress=False), progress=False)
    first.train(iterations=1)
    first.close()
    torch.manual_seed(123)  # the driver's global RNG plays no part in training
    resumed = start_trainer(Run.open(tmp_path / "resumed"), resume=True, progress=False)
    assert resumed.iteration == 1
    resumed.train()
    resumed.close()
    for a, b in zip(straight.learner.sac.policy.parameters(), resumed.learner.sac.policy.parameters()):
        assert torch.equal(a, b)
    assert straight.transitions == resumed.transitions == 50


# --- bad input -------------------------------------------------------------------------------


def test_checkpoint_of_another_method_or_task_is_refused(tmp_path):
    cfg = TrainConfig(method="sac", iterations=1, tools=TOOLS, base_iterations=1)
    trainer = start_trainer(Run.create(cfg, tmp_path / "sac", progress=False), progress=False)
    trainer.train()
    trainer.close()
    path = tmp_path / "sac" / "checkpoints" / "last.pt"
    with pytest.raises(CheckpointError, match="method: checkpoint has 'sac', expected 'at'"):
        load_checkpoint(path, expect={"method": "at"})
    with pytest.raises(CheckpointError, match="task: checkpoint has 'push', expected 'lift'"):
        load_checkpoint(path, expect={"task": "lift"})
    with pytest.raises(CheckpointError, match="no checkpoint at"):
        load_checkpoint(tmp_path / "nothing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read checkpoint"):
        load_checkpoint(tmp_path / "junk.pt")


def test_nan_in_observations_or_rewards_is_reported_with_its_origin():
    buffer = ReplayBuffer()
    bad = episode(5, tool="hammer")
    bad.obs["state"][3, 1] = np.nan
    with pytest.raises(NonFiniteError, match=r"obs/state at step 3 \(tool hammer\)"):
        buffer.add(bad)
    bad = episode(5, tool="axe")
    bad.rewards[2] = np.inf
    with pytest.raises(NonFiniteError, match=r"rewards at step 2 \(tool axe\)"):
        buffer.add(bad)
    assert len(buffer) == 0


FROZEN_HEAP = r"""
import gc, json, psutil
from atla_ms.learners.rollout import make_collection_env
env = make_collection_env("push", "state", ["hammer", "wrench"])
frozen = gc.get_freeze_count()
process = psutil.Process()
rss = []
for i in range(40):
    env.reset(seed=i, options={"tool": ["hammer", "wrench"][i % 2]})
    rss.append(process.memory_info().rss)
print(json.dumps({"frozen": frozen, "untracked_scene": len(gc.get_objects()), "growth_mb": (rss[-1] - rss[9]) / 2**20}))
"""


def test_collection_env_freezes_the_long_lived_heap_without_leaking_scenes():
    """Tool changes rebuild the scene; with the heap frozen the old scenes must still be freed."""
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", FROZEN_HEAP], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["frozen"] > 100_000, "the warm-up heap is frozen"
    assert report["untracked_scene"] < report["frozen"] / 10, "only the live scene is left for the collector to scan"
    assert report["growth_mb"] < 20, (
        f"scenes are freed after tool changes ({report['growth_mb']:.1f} MiB growth over 30 changes)"
    )


# --- configuration ---------------------------------------------------------------------------


def test_a_config_json_of_the_first_cut_reads_as_what_it_ran():
    """It kept B and the replay ratio in ``reptile``, corpus edits as strings, and recorded
    sac.hidden 128 for every method although at-xl's networks were 256 wide."""
    from atla_ms.learners import CorpusEdit

    old = {
        "method": "at-xl",
        "iterations": 3,
        "sac": {"hidden": 128, "lr": 3e-4},
        "reptile": {"base_iterations": 2, "replay_ratio": 8.0, "meta_lr": 1e-3},
        "corpus_edits": ["remove:trowel:handle"],
        "tools": ["hammer"],
    }
    config = TrainConfig.from_dict(old)
    assert (config.base_iterations, config.sac.replay_ratio, config.sac.hidden) == (2, 8.0, 256)
    assert config.corpus_edits == (CorpusEdit("remove", "trowel", "handle"),) and config.tools == ("hammer",)
    assert TrainConfig.from_dict(config.to_dict()) == config, "a new config.json round-trips"


@pytest.mark.parametrize(
    "fields,message",
    [
        ({"iterations": -3}, "iterations must be 1 or more, not -3"),
        ({"method": "magic"}, "unknown method 'magic'"),
        ({"language": "klingon"}, "unknown language 'klingon'"),
        ({"iterations": None}, "cannot use"),
        ({"warp_drive": True, "reptile": {"flux": 1}}, "cannot use"),
        ({"reptile": {"meta_fraction": 1.5}}, "reptile.meta_fraction must satisfy"),
        ({"sac": {"lr": 0}}, "sac.lr must satisfy"),
        ({"method": "atla", "overlap_collection": True}, "overlap_collection applies to the multi-task baselines"),
        ({"method": "sac", "reptile": {"use_meta_buffer": False}}, "use_meta_buffer=False applies to the meta methods"),
    ],
)
def test_an_impossible_config_is_refused_while_it_is_read(fields, message):
    from atla_ms.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        TrainConfig.from_dict(fields)


def test_train_refuses_bad_options_before_any_work(tmp_path):
    import subprocess
    import sys

    def train(*args):
        command = [sys.executable, "-m", "atla_ms.cli", "train", "--run-dir", str(tmp_path / "run"), *args]
        return subprocess.run(command, capture_output=True, text=True, timeout=300)

    negative = train("--iterations", "-3")
    assert negative.returncode == 2 and "iterations must be 1 or more, not -3" in negative.stderr
    language = train("--language", "klingon")
    assert language.returncode == 2 and "klingon" in language.stderr
    assert not (tmp_path / "run").exists(), "nothing written"


def test_each_adaptation_draws_its_update_noise_from_its_own_seed(tmp_path):
    run = Run.build(TrainConfig(method="sac", tools=("hammer",)), tmp_path, progress=False)
    trained = Learner(run.learner_spec(), Mode.MULTITASK).sac.state_dict()
    noise = [
        torch.randn(4, generator=Learner(run.learner_spec(seed=s), Mode.ADAPTING, trained).sac.generator)
        for s in (0, 0, 1)
    ]
    assert torch.equal(noise[0], noise[1]) and not torch.equal(noise[0], noise[2])


def test_adaptation_variants_warm_up_and_fresh_optimisers(tmp_path):
    from atla_ms.learners.adaptation_options import AdaptationOptions

    run = Run.build(TrainConfig(method="sac", tools=("hammer",)), tmp_path, progress=False)
    trainer_side = Learner(run.learner_spec(), Mode.MULTITASK)
    state_dim = run.spec.state_dim
    trainer_side.add_and_update(
        [episode(30, state_dim=state_dim, action_dim=run.action_dim, value=v) for v in (0.1, 0.2)]
    )
    trained = trainer_side.sac.state_dict()
    assert trained["critic_opt"]["state"], "training left Adam moments behind"

    warm = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(warmup_transitions=50))
    before = warm.weights()[1]
    assert warm.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)]) == {} and np.array_equal(
        before, warm.weights()[1]
    )
    warm.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    assert not np.array_equal(before, warm.weights()[1]), "updates start once 50 transitions are in"
    assert warm.updates - trained["updates"] == 3, "then only the round's own (25 transitions: 3 updates)"
    catch_up = Learner(
        run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(warmup_transitions=50, warmup_catch_up=True)
    )
    for _ in range(2):
        catch_up.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    assert catch_up.updates - trained["updates"] == 6, "a warm-up that catches up keeps the update count"
    reuse = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(replay_ratio=64.0))
    reuse.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    assert reuse.updates - trained["updates"] == 12, "64 x 25 / 128 updates for a round of 25 transitions"

    def flat(module) -> torch.Tensor:
        return torch.cat([p.detach().flatten().clone() for p in module.parameters()])

    critic_first = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(critic_first_transitions=50))
    actor, critic = flat(critic_first.sac.policy.actor), flat(critic_first.sac.critic)
    target = flat(critic_first.sac.target_critic)
    critic_first.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    assert torch.equal(actor, flat(critic_first.sac.policy.actor)), "the actor head waits"
    assert not torch.equal(critic, flat(critic_first.sac.critic)), "the critic learns from the first round"
    assert not torch.equal(target, flat(critic_first.sac.target_critic)), "and its targets follow"
    critic_first.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    assert not torch.equal(actor, flat(critic_first.sac.policy.actor)), "the actor learns once 50 transitions are in"
    by_rounds = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(critic_first_rounds=1))
    by_rounds.add_and_update([episode(40, state_dim=state_dim, action_dim=run.action_dim)])
    assert torch.equal(actor, flat(by_rounds.sac.policy.actor)), "the actor waits out round 1, however long"
    assert not torch.equal(critic, flat(by_rounds.sac.critic))
    by_rounds.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    assert not torch.equal(actor, flat(by_rounds.sac.policy.actor)), "and learns from round 2's updates"
    warming = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(actor_warmup_rounds=2))
    actor_lrs, update = [], warming.sac.update

    def recording_update(batch, actor=True, critic=True):
        actor_lrs.extend([warming.sac.actor_lr] if actor else [])
        return update(batch, actor=actor, critic=critic)

    warming.sac.update = recording_update
    for _ in range(4):  # round 1 the critic's alone, rounds 2-3 the warm-up, round 4 at the full rate
        warming.add_and_update([episode(25, state_dim=state_dim, action_dim=run.action_dim)])
    full = run.config.sac.lr
    assert actor_lrs == pytest.approx([full * k / 6 for k in range(1, 7)] + [full] * 3), "linear, update by update"
    assert warming.sac.actor_lr == full

    # the critic anchor, on a method with a language head (part of the encoder it pulls back)
    la = Run.build(TrainConfig(method="sac-la", tools=("hammer",)), tmp_path / "sac-la", progress=False)
    la_trained = Learner(la.learner_spec(), Mode.MULTITASK).sac.state_dict()
    start = Learner(la.learner_spec(), Mode.ADAPTING, la_trained).sac
    trained_sides = flat(start.policy.encoder), flat(start.critic)

    def moved(options) -> tuple[float, float]:  # encoder's and critics' squared distances from the trained
        learner = Learner(la.learner_spec(), Mode.ADAPTING, la_trained, options)
        for v in (0.5, 0.9, 0.1):
            learner.add_and_update([episode(25, state_dim=state_dim, action_dim=la.action_dim, value=v)])
        now = flat(learner.sac.policy.encoder), flat(learner.sac.critic)
        return tuple(float(((a - b) ** 2).sum()) for a, b in zip(now, trained_sides))

    free, anchored = moved(AdaptationOptions()), moved(AdaptationOptions(critic_anchor=100.0))
    for part, f, a in zip(("encoder", "critics"), free, anchored):
        assert 0 < a < f / 2, f"the anchor holds the {part} near the trained weights, not still"

    def acts_apart(options) -> float:  # how far the deterministic actions moved on fixed states
        learner = Learner(la.learner_spec(), Mode.ADAPTING, la_trained, options)
        states, language = {"state": torch.rand(64, state_dim)}, learner.sac.language(np.zeros(64, np.int64))
        features = learner.sac.policy.encoder(states, language)
        before = learner.sac.policy.actor(features, deterministic=True)[0].detach()
        for v in (0.5, 0.9, 0.1, 0.3):
            learner.add_and_update([episode(50, state_dim=state_dim, action_dim=la.action_dim, value=v)])
        features = learner.sac.policy.encoder(states, language)
        return float((learner.sac.policy.actor(features, deterministic=True)[0] - before).pow(2).sum(-1).mean())

    loose, held = (
        acts_apart(AdaptationOptions(freeze_encoder=True)),
        acts_apart(AdaptationOptions(freeze_encoder=True, actor_anchor=100.0)),
    )
    assert 0 <= held < loose / 2, "the actor anchor holds the policy's actions near the trained ones"

    seen = {"state": torch.tensor([0.5, 0.9, 0.1, 0.3]).repeat_interleave(16)[:, None].expand(64, state_dim)}
    untried = torch.rand(64, run.action_dim, generator=torch.Generator().manual_seed(0)) * 2 - 1

    def untried_over_tried(options) -> float:  # on the states it learnt from: Q of other actions less Q of theirs (0)
        learner = Learner(run.learner_spec(), Mode.ADAPTING, trained, options)
        for v in (0.5, 0.9, 0.1, 0.3):
            learner.add_and_update([episode(50, state_dim=state_dim, action_dim=run.action_dim, value=v)])
        with torch.no_grad():
            features = learner.sac.policy.encoder(seen, None)
            return float(
                (learner.sac.critic(features, untried)[0] - learner.sac.critic(features, 0 * untried)[0]).mean()
            )

    # the control draws the penalty's random numbers and adds next to nothing: only the penalty differs
    control, conservative = (untried_over_tried(AdaptationOptions(conservative_critic=w)) for w in (1e-6, 5.0))
    assert conservative < control - 0.05, "the conservative penalty ranks untried actions below the tried one"
    with pytest.raises(ValueError, match="conservative critic's weight must be 0 or more"):
        AdaptationOptions(conservative_critic=-1.0)

    fresh = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(fresh_optimizers=True))
    carried = Learner(run.learner_spec(), Mode.ADAPTING, trained)
    assert not fresh.sac.critic_opt.state_dict()["state"] and carried.sac.critic_opt.state_dict()["state"]

    slow = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(lr=1e-4))
    lrs = {g["lr"] for opt in (slow.sac.critic_opt, slow.sac.actor_opt) for g in opt.param_groups}
    assert lrs == {1e-4} and slow.sac.critic_opt.state_dict()["state"], "a smaller step, the moments kept"
    assert {g["lr"] for g in carried.sac.critic_opt.param_groups} == {run.config.sac.lr}
    with pytest.raises(ValueError, match="learning rate must be > 0"):
        AdaptationOptions(lr=0.0)

    with pytest.raises(ValueError, match="learn=actor holds the critic side"):
        AdaptationOptions(learn="actor")  # the default's critic first would leave round 1 without updates
    with pytest.raises(ValueError, match="conservative critic penalty would never apply"):
        replace(AdaptationOptions.alg2(), learn="actor", conservative_critic=1.0)
    # one side learns alone: the actor on the trained critic side, or the critic side under a still actor
    for learn, still, moves in (("actor", ("encoder", "critic"), ("actor",)), ("critic", ("actor",), ("critic",))):
        learner = Learner(run.learner_spec(), Mode.ADAPTING, trained, replace(AdaptationOptions.alg2(), learn=learn))
        parts = {"encoder": learner.sac.policy.encoder, "actor": learner.sac.policy.actor, "critic": learner.sac.critic}
        before = {k: flat(m) for k, m in parts.items()}
        learner.add_and_update([episode(50, state_dim=state_dim, action_dim=run.action_dim, value=0.7)])
        assert all(torch.equal(before[k], flat(parts[k])) for k in still), f"learn={learn}: {still} stay"
        assert all(not torch.equal(before[k], flat(parts[k])) for k in moves), f"learn={learn}: {moves} move"


def test_keeping_the_best_round_ends_with_the_weights_whose_episodes_scored_highest(tmp_path):
    from atla_ms.learners.adaptation_options import AdaptationOptions

    run = Run.build(TrainConfig(method="sac", tools=("hammer",)), tmp_path, progress=False)
    trained = Learner(run.learner_spec(), Mode.MULTITASK).sac.state_dict()
    dims = {"state_dim": run.spec.state_dim, "action_dim": run.action_dim}
    # every reward is 1, so an episode's return is its length: the second round scores highest
    options = AdaptationOptions(keep_best_round=True, critic_first_rounds=0)  # the actor moves every round
    keeping = Learner(run.learner_spec(), Mode.ADAPTING, trained, options)
    plain = Learner(run.learner_spec(), Mode.ADAPTING, trained, replace(options, keep_best_round=False))
    collected_with = []
    for length in (20, 40, 30):
        collected_with.append(keeping.weights()[1])
        for learner in (keeping, plain):
            learner.add_and_update([episode(length, **dims)])
    last = keeping.weights()
    assert np.array_equal(last[1], plain.weights()[1]), "the option changes no update, only what is kept"
    assert not any(np.array_equal(w, collected_with[1]) for w in (collected_with[0], collected_with[2], last[1]))
    assert keeping.end_adaptation() == 1, "after one round of updates"
    version, kept = keeping.weights()
    assert np.array_equal(kept, collected_with[1]) and version > last[0], "the workers are told to fetch them"
    assert plain.end_adaptation() is None and np.array_equal(plain.weights()[1], last[1])


def test_a_calibrated_conservative_critic_stops_pushing_down_where_q_is_below_the_episodes_value(tmp_path):
    """Cal-QL: each new-tool transition carries its state's discounted return (the critic's
    value of the last state as its tail); the penalty's policy-action Q is floored there, so
    with a floor above every Q the penalty's gradient is that of raising the data's Q alone."""
    from atla_ms.learners.adaptation_options import AdaptationOptions
    from atla_ms.learners.buffers import ReplayBuffer, sample_mixed

    run = Run.build(TrainConfig(method="sac", tools=("hammer",)), tmp_path, progress=False)
    trained = Learner(run.learner_spec(), Mode.MULTITASK).sac.state_dict()
    dims = dict(state_dim=run.spec.state_dim, action_dim=run.action_dim)
    with pytest.raises(ValueError, match="calibrates the conservative penalty, which is off"):
        AdaptationOptions(calibrated_critic=True)
    options = AdaptationOptions(conservative_critic=1.0, calibrated_critic=True, critic_first_rounds=0)
    learner = Learner(run.learner_spec(), Mode.ADAPTING, trained, options)
    sac, gamma = learner.sac, run.config.sac.gamma

    new = episode(25, **dims, value=0.3)
    tail = sac.discounted_returns(new)[-1] - 1.0  # the last step's reward is 1: the rest is the tail, discounted
    assert tail != 0, "a time limit bootstraps from the critic"
    expected = [sum(gamma**k for k in range(25 - t)) + gamma ** (25 - t - 1) * tail for t in range(25)]
    assert sac.discounted_returns(new) == pytest.approx(expected, rel=1e-5)
    ended = replace(new, terminated=np.r_[np.zeros(24, bool), True])
    assert sac.discounted_returns(ended) == pytest.approx([sum(gamma**k for k in range(25 - t)) for t in range(25)])

    learner.add_and_update([new])
    (kept,) = learner.buffer.episodes
    assert kept.values is not None and new.values is None, "the learner's copy carries the values"
    prior = ReplayBuffer(None)
    prior.add(episode(50, **dims, value=0.9))
    batch = sample_mixed(learner.buffer, prior, 128, 0.25, np.random.default_rng(0))
    assert np.isnan(batch.values[batch.from_meta]).all() and np.isfinite(batch.values[~batch.from_meta]).all()

    features = sac.policy.encoder({"state": torch.as_tensor(batch.obs["state"])}, None).detach()
    actions = torch.as_tensor(batch.actions)

    def gap_gradient(values) -> tuple[float, list[torch.Tensor]]:
        sac.generator.manual_seed(1)
        sac.critic.zero_grad()
        gap = sac._conservative_gap(features, actions, values)
        gap.backward()
        return float(gap.detach()), [p.grad.clone() for p in sac.critic.parameters()]

    plain, nan_floor = gap_gradient(None), gap_gradient(np.full(128, np.nan, np.float32))
    assert plain[0] == pytest.approx(nan_floor[0]) and all(torch.equal(a, b) for a, b in zip(plain[1], nan_floor[1]))
    high, floored = gap_gradient(np.full(128, 1e4, np.float32))
    assert high > plain[0] + 1e3, "a floor far above Q dominates the soft maximum"
    sac.critic.zero_grad()
    (-sum(q.mean() for q in sac.critic(features, actions))).backward()
    data_only = [p.grad for p in sac.critic.parameters()]
    assert all(torch.allclose(a, b, atol=1e-6) for a, b in zip(floored, data_only)), "only the data's Q is raised"
    assert not all(torch.allclose(a, b, atol=1e-6) for a, b in zip(plain[1], data_only)), "uncalibrated: it pushes too"


def test_adapting_with_prior_data_mixes_the_training_replay_into_every_batch(tmp_path, monkeypatch):
    """prior_fraction: that share of each batch comes from the run's training replay, the rest
    from the new tool's buffer; without a prior buffer such options are refused."""
    from atla_ms.learners import learner as learner_module
    from atla_ms.learners.adaptation_options import AdaptationOptions
    from atla_ms.learners.buffers import ReplayBuffer

    run = Run.build(TrainConfig(method="sac", tools=("hammer",)), tmp_path, progress=False)
    trained = Learner(run.learner_spec(), Mode.MULTITASK).sac.state_dict()
    dims = dict(state_dim=run.spec.state_dim, action_dim=run.action_dim)
    prior = ReplayBuffer(None)
    prior.add(episode(200, **dims, value=0.9))
    options = AdaptationOptions(prior_fraction=0.25)
    assert options.needs_prior and not AdaptationOptions().needs_prior
    with pytest.raises(ValueError, match="read the run's training replay: pass it as prior"):
        Learner(run.learner_spec(), Mode.ADAPTING, trained, options)
    drawn = []
    real = learner_module.sample_mixed
    monkeypatch.setattr(learner_module, "sample_mixed", lambda *a: drawn.append(real(*a)) or drawn[-1])
    learner = Learner(run.learner_spec(), Mode.ADAPTING, trained, options, prior)
    assert len(learner.buffer) == 0, "no prefill asked for"
    learner.add_and_update([episode(200, **dims, value=0.1)])
    assert drawn and all(int(b.from_meta.sum()) == 32 for b in drawn), "a quarter of 128 from the prior, each batch"
    for b in drawn:
        state = b.obs["state"]
        assert np.isclose(state[b.from_meta], 0.9).all() and np.isclose(state[~b.from_meta], 0.1).all()
    # a prefill starts the new tool's buffer from the prior replay, as Alg. 1 starts each visit;
    # a warm-up counts the new tool's transitions only
    prior.add(episode(100, **dims, value=0.8))
    prefilled = Learner(
        run.learner_spec(),
        Mode.ADAPTING,
        trained,
        AdaptationOptions(prefill_transitions=150, warmup_transitions=50),
        prior,
    )
    assert 150 <= len(prefilled.buffer) <= 300 and prefilled.collected == 0
    refit_options = AdaptationOptions(critic_refit_updates=5, learn="critic")
    refit = Learner(run.learner_spec(), Mode.ADAPTING, trained, refit_options, prior)
    untouched = Learner(run.learner_spec(), Mode.ADAPTING, trained, AdaptationOptions(learn="critic"))
    for learner in (refit, untouched):
        learner.add_and_update([episode(25, **dims)])
    assert refit.updates == untouched.updates + 5, "the critic's refit on the prior replay comes first"
    assert torch.equal(
        torch.cat([p.flatten() for p in refit.sac.policy.actor.parameters()]),
        torch.cat([p.flatten() for p in untouched.sac.policy.actor.parameters()]),
    ), "the actor waits while the critic refits"
    before = prefilled.weights()[1]
    assert prefilled.add_and_update([episode(25, **dims)]) == {} and np.array_equal(before, prefilled.weights()[1])


def test_a_run_keeps_its_training_tools_when_the_library_grows(tmp_path, monkeypatch):
    """config.json names the tools the run resolved, so that a tool imported later (into the
    train split) neither joins the run on resume nor shifts its description rows; one imported
    into the test split joins its table after them."""
    import json

    import trimesh

    from atla_ms.language.corpus import add_free_descriptions
    from atla_ms.tools import tool_names
    from atla_ms.tools.importer import import_mesh

    monkeypatch.setenv("ATLA_MS_TOOLS_DIR", str(tmp_path / "tools"))
    run = Run.create(TrainConfig(method="atla"), tmp_path / "run", progress=False)
    train_split = tool_names("train")
    assert list(run.tools) == train_split == json.loads((tmp_path / "run" / "config.json").read_text())["tools"]
    rows = run.table.rows("hammer").tolist()
    src = tmp_path / "aaa.stl"  # sorts first: it would shift every description row
    trimesh.creation.box(extents=[0.2, 0.03, 0.03]).export(src)
    import_mesh(src, "aaa-bar")  # no descriptions either: a run that took it in would fail
    assert tool_names("train") == ["aaa-bar", *train_split]
    again = Run.open(tmp_path / "run")
    assert again.tools == run.tools and again.table.rows("hammer").tolist() == rows
    # A tool imported into the test split joins the table, for adaptation, after every row the run knew.
    monkeypatch.setenv("ATLA_MS_CORPUS_DIR", str(tmp_path / "corpus"))
    import_mesh(src, "aab-scoop", split="test")
    add_free_descriptions("aab-scoop", ["A scoop has a deep bowl.", "It scoops flour."], tmp_path / "corpus")
    grown = Run.open(tmp_path / "run").table
    n = len(run.table.ids)
    assert grown.tools[:n] == run.table.tools and np.array_equal(grown.vectors[:n], run.table.vectors)
    assert grown.rows("aab-scoop").tolist() == [n, n + 1]
