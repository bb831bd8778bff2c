"""Language: corpus structure and edits, encoder, embedding cache, generator against a real
local HTTP server, CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

from atla_ms.language.corpus import Corpus, LanguageError, add_free_descriptions
from atla_ms.language.embeddings import EmbeddingTable, cache_path, embed_corpus

NO_USER = Path("/nonexistent-user-corpus")


@pytest.fixture(scope="module")
def corpus() -> Corpus:
    return Corpus.load(user_dir=NO_USER)


@pytest.fixture(scope="module")
def encoder():
    from atla_ms.language.encoder import TextEncoder

    return TextEncoder("minilm")


def small(corpus: Corpus, tools=("hammer", "mallet", "wineglass")) -> Corpus:
    """Three tools, 16 descriptions each: enough for cache tests, fast to embed."""
    edited = corpus
    for tool in tools:
        edited = edited.with_replaced(tool, [d.text for d in corpus.descriptions(tool)[::50]])
    return Corpus({t: edited.text(t) for t in tools})


# --- corpus ----------------------------------------------------------------------------------


def test_corpus_has_800_descriptions_for_each_of_36_tools(corpus):
    from atla_ms.tools import tool_names

    assert corpus.tools() == sorted(tool_names(tools_dir=Path("/nonexistent")))
    for tool in corpus.tools():
        descriptions = corpus.descriptions(tool)
        assert len(descriptions) == 800
        assert len({d.id for d in descriptions}) == 800 and len({d.text for d in descriptions}) == 800


def test_descriptions_pair_a_shape_type_and_a_use_type_paragraph_in_either_order(corpus):
    text = corpus.text("trowel")
    shape_type = set(text.paragraphs["shape"] + text.paragraphs["geometry"])
    use_type = set(text.paragraphs["common use"] + text.paragraphs["purpose"])
    for feature, paragraphs in text.paragraphs.items():
        assert len(paragraphs) == 10 and len(set(paragraphs)) == 10, feature
        for p in paragraphs:
            assert p.endswith(".") and 1 <= p.count(". ") + 1 <= 2, p
    firsts = {"shape": 0, "use": 0}
    for d in corpus.descriptions("trowel"):
        first, second = d.id.split("/")[1].split("+")
        if first[0] in "sg":
            assert second[0] in "up"
            firsts["shape"] += 1
        else:
            assert first[0] in "up" and second[0] in "sg"
            firsts["use"] += 1
        assert any(d.text.startswith(p) for p in (shape_type if first[0] in "sg" else use_type))
    assert firsts == {"shape": 400, "use": 400}


def test_the_shipped_corpus_is_what_the_authored_facts_generate(tmp_path):
    """assets/descriptions is generated ('atla-ms language generate'): a hand edit there would be
    lost at the next generation, so the shipped files must equal a fresh generation."""
    from atla_ms.language.corpus import build_builtin_corpus, builtin_corpus_dir

    written = build_builtin_corpus(tmp_path)
    assert len(written) == 36
    for path in written:
        assert path.read_bytes() == (builtin_corpus_dir() / path.name).read_bytes(), path.name


def test_no_paragraph_repeats_within_a_tool(corpus):
    for tool in corpus.tools():
        paragraphs = [p for ps in corpus.text(tool).paragraphs.values() for p in ps]
        assert len(paragraphs) == len(set(paragraphs)) == 40, tool


def test_description_ids_are_stable(corpus):
    d = corpus.descriptions("hammer")
    assert d[0].id == "hammer/s0+u0" and d[1].id == "hammer/u0+s0"
    assert (
        d[1].text
        == f"{corpus.text('hammer').paragraphs['common use'][0]} {corpus.text('hammer').paragraphs['shape'][0]}"
    )


def test_seeded_sampling_is_reproducible(corpus):
    a = [corpus.sample("axe", np.random.default_rng(3)).id for _ in range(1)] + [
        corpus.sample("axe", np.random.default_rng(3)).id
    ]
    assert a[0] == a[1]
    rng1, rng2 = np.random.default_rng(5), np.random.default_rng(5)
    assert [corpus.sample("axe", rng1).id for _ in range(20)] == [corpus.sample("axe", rng2).id for _ in range(20)]
    assert len({corpus.sample("axe", rng1).id for _ in range(50)}) > 20


def test_ablation_edits(corpus):
    single = corpus.with_replaced("crowbar", ["A crowbar is a long and thin bar."])
    assert [d.text for d in single.descriptions("crowbar")] == ["A crowbar is a long and thin bar."]
    assert len(corpus.descriptions("crowbar")) == 800, "the original corpus is untouched"
    no_handle = corpus.without_phrase("trowel", "handle")
    assert any("handle" in d.text for d in corpus.descriptions("trowel"))
    assert not any("handle" in d.text.lower() for d in no_handle.descriptions("trowel"))
    assert len(no_handle.descriptions("trowel")) == 800
    assert no_handle.digest() != corpus.digest()
    with pytest.raises(LanguageError):
        corpus.with_replaced("crowbar", ["  "])


def test_random_language_controls_keep_the_table_and_drop_the_meaning():
    """random: standard-normal vectors (about 7x the descriptions' magnitude); random-matched:
    the same draws at the descriptions' per-dimension mean and spread, unrelated to them."""
    from atla_ms.learners.config import TrainConfig
    from atla_ms.learners.methods import get_method
    from atla_ms.learners.run import RANDOM_LANGUAGE_SEED, build_language

    tools = ["hammer", "wrench"]

    def table(language: str) -> EmbeddingTable:
        config = TrainConfig(method="sac-la", tools=tuple(tools), descriptions_per_tool=5, language=language)
        return build_language(config, get_method("sac-la"), tools, progress=False)

    text, random, matched = table("text"), table("random"), table("random-matched")
    assert text.ids == random.ids == matched.ids and text.vectors.shape == random.vectors.shape
    t, r, m = text.vectors, random.vectors, matched.vectors
    legacy = np.random.default_rng(RANDOM_LANGUAGE_SEED).standard_normal(r.shape).astype(np.float32)
    assert np.array_equal(r, legacy), "runs trained with the first control keep their vectors"
    assert r.std() > 4 * t.std(), "the first control is on another scale"
    assert np.abs(m.mean(0) - t.mean(0)).mean() < 0.3 * t.std(0).mean(), "per-dimension means kept"
    live = t.std(0) > 1e-6  # MiniLM leaves 3 of its 384 dimensions at about 0 for every text
    assert abs(np.median(m.std(0)[live] / t.std(0)[live]) - 1) < 0.2, "per-dimension spread kept"
    assert np.allclose((m - t.mean(0))[:, live] / t.std(0)[live], r[:, live], atol=1e-4), "the same draws"
    assert abs(np.corrcoef((m - t.mean(0)).ravel(), (t - t.mean(0)).ravel())[0, 1]) < 0.1, "no meaning left"


def test_a_random_language_run_refuses_new_tools(tmp_path):
    """Its vectors are drawn for the table's rows, so adding a tool's rows would change the
    vectors it was trained with: adapting it to an imported tool is refused, in one line."""
    from atla_ms.errors import ConfigError
    from atla_ms.learners.config import TrainConfig
    from atla_ms.learners.run import Run

    config = TrainConfig(method="sac-la", tools=("hammer", "wrench"), descriptions_per_tool=2, language="random")
    run = Run.create(config, tmp_path / "run", progress=False)
    with pytest.raises(ConfigError, match="trained with language='random'.*adapt a run trained on descriptions"):
        run.with_tools(["axe"])


def test_a_users_tool_joins_a_trained_runs_table_without_moving_its_rows(tmp_path, monkeypatch):
    """`atla-ms adapt` adds the user's tool to the run's table. The run's replay stores row
    indices, so every row it trained with stays where it was, even for a name sorting first."""
    from atla_ms.learners.config import TrainConfig
    from atla_ms.learners.run import Run

    monkeypatch.setenv("ATLA_MS_CORPUS_DIR", str(tmp_path / "corpus"))
    add_free_descriptions("aaa-scoop", ["A scoop has a deep bowl.", "It scoops flour."], tmp_path / "corpus")
    run = Run.create(
        TrainConfig(method="sac-la", tools=("hammer", "wrench"), descriptions_per_tool=2), tmp_path / "run"
    )
    before, after = run.table, run.with_tools(["aaa-scoop"]).table
    assert (
        np.array_equal(after.vectors[: len(before.ids)], before.vectors) and after.ids[: len(before.ids)] == before.ids
    )
    for tool in dict.fromkeys(before.tools):
        assert np.array_equal(before.rows(tool), after.rows(tool))
    assert [after.ids[i] for i in after.rows("aaa-scoop")] == ["aaa-scoop/t0", "aaa-scoop/t1"]


def test_a_description_ablation_applied_to_a_trained_run_changes_only_the_edited_test_tool(tmp_path):
    """The paper's crowbar edit on a run's table at adaptation time: the crowbar's rows become
    the one sentence, and every other tool keeps the descriptions it had (the edit comes
    after sampling). An edit of a training tool, or a method without language, is refused."""
    from atla_ms.errors import ConfigError
    from atla_ms.learners.ablations import description_edits
    from atla_ms.learners.config import CorpusEdit, TrainConfig
    from atla_ms.learners.run import Run

    config = TrainConfig(method="sac-la", tools=("hammer", "wrench"), descriptions_per_tool=3)
    run = Run.create(config, tmp_path / "run", progress=False)
    edited = run.with_corpus_edits(description_edits("crowbar-single-sentence"))
    before, after = run.table, edited.table
    assert len(after.rows("crowbar")) == 1 and len(before.rows("crowbar")) == 3
    for tool in ("hammer", "wrench", "spoon", "trowel"):  # each row where it was: a replay stores row indices
        assert np.array_equal(before.rows(tool), after.rows(tool))
        assert np.allclose(before.vectors[before.rows(tool)], after.vectors[after.rows(tool)], atol=1e-5)
    crowbar = after.vectors[after.rows("crowbar")][0]
    assert not np.allclose(crowbar, before.vectors[before.rows("crowbar")][0], atol=1e-3)
    trowel = run.with_corpus_edits(description_edits("trowel-no-handle")).table
    assert not np.allclose(trowel.vectors[trowel.rows("trowel")], before.vectors[before.rows("trowel")], atol=1e-3)
    with pytest.raises(ConfigError, match="changes the descriptions of hammer, a tool this run trained on"):
        run.with_corpus_edits((CorpusEdit("replace", "hammer", "A hammer is heavy."),))
    plain = Run.create(TrainConfig(method="sac", tools=("hammer",)), tmp_path / "sac", progress=False)
    with pytest.raises(ConfigError, match="sac reads no descriptions"):
        plain.with_corpus_edits(description_edits("trowel-no-handle"))


def test_tool_without_descriptions_is_a_clear_error(corpus):
    with pytest.raises(LanguageError, match="has no descriptions: add some with 'atla-ms tools import"):
        corpus.descriptions("my-new-tool")


def test_imported_tool_descriptions_join_the_corpus(tmp_path):
    add_free_descriptions(
        "my-scoop", ["A scoop has a deep bowl and a short handle.", "It is used to scoop flour."], tmp_path
    )
    corpus = Corpus.load(user_dir=tmp_path)
    assert [d.id for d in corpus.descriptions("my-scoop")] == ["my-scoop/t0", "my-scoop/t1"]
    assert len(corpus.descriptions("hammer")) == 800
    with pytest.raises(LanguageError, match="empty"):
        add_free_descriptions("my-scoop", ["   "], tmp_path)


# --- encoder and cache -----------------------------------------------------------------------


def test_encoder_is_deterministic_and_discriminative(encoder):
    a = encoder.encode(["A hammer has a heavy head.", "A hammer has a heavy head.", "A wineglass has a thin stem."])
    assert a.dtype == np.float32 and a.shape == (3, 384)
    assert np.array_equal(a[0], a[1])
    assert not np.allclose(a[0], a[2])
    batched = encoder.encode(["A hammer has a heavy head.", "A spoon has a bowl."], batch_size=2)
    assert np.allclose(batched[0], a[0], atol=1e-5), "batching does not change a vector"
    assert all(not p.requires_grad for p in encoder.model.parameters()) and not encoder.model.training


def test_tiny_stand_in_is_smaller(encoder):
    from atla_ms.language.encoder import TextEncoder

    tiny = TextEncoder("minilm-tiny")
    assert tiny.dim == 128 and len(tiny.model.encoder.layer) == 2
    assert tiny.key != encoder.key


def test_similar_tools_lie_closer_than_dissimilar_ones(corpus, encoder):
    def centroid(tool):
        e = encoder.encode([d.text for d in corpus.descriptions(tool)[::25]])
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        return e.mean(0) / np.linalg.norm(e.mean(0))

    hammer, mallet, wineglass, banana = (centroid(t) for t in ("hammer", "mallet", "wineglass", "banana"))
    assert hammer @ mallet > hammer @ wineglass + 0.1
    assert hammer @ mallet > hammer @ banana + 0.1


def test_cache_hit_and_invalidation(tmp_path, corpus, encoder):
    sub = small(corpus)
    table = embed_corpus(sub, encoder, cache_dir=tmp_path, progress=False)
    assert table.vectors.shape == (48, 384) and table.vectors.dtype == np.float32
    assert list(table.rows("mallet")) == list(range(16, 32))
    path = cache_path(sub, encoder.key, tmp_path)
    stamp = (path / "embeddings.npy").stat().st_mtime_ns
    again = embed_corpus(sub, encoder, cache_dir=tmp_path, progress=False)
    assert (path / "embeddings.npy").stat().st_mtime_ns == stamp, "cache hit: nothing recomputed"
    assert np.array_equal(again.vectors, table.vectors) and again.ids == table.ids
    edited = sub.without_phrase("hammer", "handle")
    assert cache_path(edited, encoder.key, tmp_path) != path, "a changed corpus misses the cache"
    embed_corpus(edited, encoder, cache_dir=tmp_path, progress=False)
    assert len([p for p in tmp_path.iterdir() if not p.name.startswith(".")]) == 2


def test_interrupted_cache_write_leaves_no_partial_cache(tmp_path):
    """Kill a process while it embeds; the cache must be absent, not half-written."""
    code = (
        "import sys; from pathlib import Path; from atla_ms.language.corpus import Corpus;"
        "from atla_ms.language.encoder import TextEncoder; from atla_ms.language.embeddings import embed_corpus;"
        "c = Corpus.load(user_dir=Path('/nonexistent')); print('start', flush=True);"
        "embed_corpus(c, TextEncoder('minilm'), cache_dir=Path(sys.argv[1]), progress=False)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "start"
    time.sleep(8)  # loading the model and part of the 28,800 descriptions
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    finished = [p for p in tmp_path.iterdir() if not p.name.startswith(".")] if tmp_path.exists() else []
    assert finished == []
    with pytest.raises(FileNotFoundError):
        EmbeddingTable.load(tmp_path / "anything")


# --- generator against a real local server ---------------------------------------------------


class _Handler(BaseHTTPRequestHandler):
    mode = "ok"
    calls = 0
    auth = []

    def do_POST(self):  # noqa: N802
        type(self).calls += 1
        type(self).auth.append(self.headers.get("Authorization"))
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        prompt = body["messages"][0]["content"]
        if self.mode == "500":
            self.send_response(500)
            self.end_headers()
            return
        if self.mode == "slow":
            time.sleep(1.5)
        if self.mode == "flaky" and type(self).calls == 1:
            self.send_response(503)
            self.end_headers()
            return
        payload = (
            b"{not json"
            if self.mode == "malformed"
            else json.dumps(
                {"choices": [{"message": {"role": "assistant", "content": f"  Answer to: {prompt}\n"}}]}
            ).encode()
        )
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(payload)))
        self.end_headers()
        self.wfile.write(payload)

    def log_message(self, *args):
        pass


@pytest.fixture
def llm_server():
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    _Handler.calls, _Handler.auth, _Handler.mode = 0, [], "ok"
    yield f"http://127.0.0.1:{server.server_address[1]}/v1", _Handler
    server.shutdown()
    server.server_close()


def _describe(base_url: str, corpus_dir: Path, *extra: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, ATLA_MS_LLM_API_KEY="sk-secret-123")
    cmd = [
        sys.executable,
        "-m",
        "atla_ms.cli",
        "language",
        "describe",
        "--tool",
        "spork",
        "--name",
        "a spork",
        "--n",
        "2",
        "--features",
        "shape,purpose",
        "--base-url",
        base_url,
        "--model",
        "test-model",
        "--corpus-dir",
        str(corpus_dir),
        "--timeout",
        "0.5",
        "--retries",
        "1",
        *extra,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)


def test_generator_success_adds_paragraphs(tmp_path, llm_server):
    url, handler = llm_server
    result = _describe(url, tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads((tmp_path / "spork.json").read_text())
    assert (
        data["paragraphs"]["shape"]
        == ["Answer to: Describe the shape of a spork in a detailed and scientific response:"] * 2
    )
    assert len(data["paragraphs"]["purpose"]) == 2
    assert handler.calls == 4 and set(handler.auth) == {"Bearer sk-secret-123"}
    assert "sk-secret-123" not in result.stdout + result.stderr
    assert len(Corpus.load(user_dir=tmp_path).descriptions("spork")) == 2 * 2 * 2


@pytest.mark.parametrize(
    "mode,message", [("500", "HTTP 500"), ("slow", "timed out"), ("malformed", "malformed answer")]
)
def test_generator_failures_leave_the_corpus_unchanged(tmp_path, llm_server, mode, message):
    url, handler = llm_server
    handler.mode = mode
    result = _describe(url, tmp_path)
    assert result.returncode == 2
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and message in errors[0], result.stderr
    assert result.stderr.strip().splitlines()[-1] == errors[0]
    assert "sk-secret-123" not in result.stderr
    assert not (tmp_path / "spork.json").exists()


def test_describe_without_features_is_one_clear_error(tmp_path, capsys):
    from atla_ms.cli import main

    assert main(["language", "describe", "--tool", "spork", "--features", "", "--corpus-dir", str(tmp_path)]) == 2
    (error,) = capsys.readouterr().err.strip().splitlines()
    assert error == "error: --features is empty: name at least one (e.g. --features shape,purpose)"
    assert not any(tmp_path.iterdir()), "nothing written"


def test_generator_retries_a_transient_error(tmp_path, llm_server):
    url, handler = llm_server
    handler.mode = "flaky"
    result = _describe(url, tmp_path)
    assert result.returncode == 0, result.stderr
    assert handler.calls == 5  # one 503, then four answers


# --- CLI -------------------------------------------------------------------------------------


def test_stats_and_tsne_commands(tmp_path, corpus):
    sub = small(corpus)
    from atla_ms.language.corpus import write_tool_text

    corpus_dir = tmp_path / "corpus"
    for tool in sub.tools():
        write_tool_text(sub.text(tool), corpus_dir)
    env = dict(os.environ, ATLA_MS_ASSETS=str(tmp_path / "no-assets"), ATLA_MS_CACHE_DIR=str(tmp_path / "cache"))
    stats = subprocess.run(
        [sys.executable, "-m", "atla_ms.cli", "language", "stats", "--corpus-dir", str(corpus_dir)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert stats.returncode == 0, stats.stderr
    assert "tools: 3" in stats.stdout and "min 16, max 16, total 48" in stats.stdout and "not built yet" in stats.stdout
    out = tmp_path / "tsne.png"
    tsne = subprocess.run(
        [sys.executable, "-m", "atla_ms.cli", "language", "tsne", "--corpus-dir", str(corpus_dir), "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert tsne.returncode == 0, tsne.stderr
    assert out.stat().st_size > 20_000
    again = subprocess.run(
        [sys.executable, "-m", "atla_ms.cli", "language", "embed", "--corpus-dir", str(corpus_dir)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert again.returncode == 0 and again.stdout.startswith("cache hit: 48 descriptions of 3 tools, 384-d")


def test_import_with_descriptions(tmp_path, monkeypatch):
    import trimesh

    monkeypatch.setenv("ATLA_MS_TOOLS_DIR", str(tmp_path / "tools"))
    monkeypatch.setenv("ATLA_MS_CORPUS_DIR", str(tmp_path / "corpus"))
    src = tmp_path / "bar.stl"
    trimesh.creation.box(extents=[0.2, 0.02, 0.02]).export(src)
    cmd = [sys.executable, "-m", "atla_ms.cli", "tools", "import", str(src), "--name", "flat-bar"]
    empty = subprocess.run([*cmd, "--describe", " "], capture_output=True, text=True, timeout=300)
    assert empty.returncode == 2 and "empty" in empty.stderr and not (tmp_path / "tools" / "flat-bar").exists()
    ok = subprocess.run(
        [*cmd, "--describe", "A flat bar is a long thin strip of steel.", "--describe", "It is used as a lever."],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    assert [d.text for d in Corpus.load(user_dir=tmp_path / "corpus").descriptions("flat-bar")] == [
        "A flat bar is a long thin strip of steel.",
        "It is used as a lever.",
    ]
