"""The ``atla-ms`` command: one subcommand group per part of the project.

Heavy imports (SAPIEN, torch, Ray) happen inside the handlers so that ``atla-ms --help`` and
bad-input errors answer quickly. Expected errors (bad input) print one ``error:`` line and
exit with status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from atla_ms.choices import Ablation, Budget, DescriptionAblation, ObsMode, Split, TaskName, options
from atla_ms.errors import UserError, UserFacingError

# --- tools ------------------------------------------------------------------------------------


def _tools_list(args) -> int:
    from atla_ms.tools import list_tools

    tools = list_tools(args.split, tools_dir=args.tools_dir)
    print(f"{'name':<13}{'split':<7}{'source':<12}{'size x*y*z (cm)':<22}{'mass kg':>8}{'parts':>7}")
    for t in tools:
        dims = "x".join(f"{d * 100:.1f}" for d in t.dimensions)
        print(f"{t.name:<13}{t.split:<7}{t.source:<12}{dims:<22}{t.mass:>8.3g}{t.num_convex_parts:>7}")
    counts = {s: sum(t.split == s for t in tools) for s in ("train", "test")}
    print(f"{len(tools)} tools ({counts['train']} train, {counts['test']} test)")
    return 0


def _tools_show(args) -> int:
    from atla_ms.tools import get_tool
    from atla_ms.tools.preview import render_preview

    tool = get_tool(args.name, tools_dir=args.tools_dir)
    out = render_preview(tool, Path(args.out or f"{tool.name}.png"))
    print(
        f"{tool.name}: {tool.split}, {tool.source}, {tool.num_convex_parts} convex parts, {tool.mass:g} kg, "
        f"in {tool.directory}"
    )
    print(f"wrote {out}")
    return 0


def _tools_import(args) -> int:
    from atla_ms.language.corpus import add_free_descriptions, user_corpus_dir
    from atla_ms.tools.importer import import_mesh

    texts = list(args.describe or [])
    if args.describe_file:
        try:
            texts += [line for line in args.describe_file.read_text().splitlines() if line.strip()]
        except OSError as exc:
            raise UserError(f"cannot read --describe-file {args.describe_file}: {exc.strerror}") from exc
    if (args.describe is not None or args.describe_file) and not any(t.strip() for t in texts):
        raise UserError("a --describe text is empty: give a sentence or two about the tool's shape and use")
    plan = import_mesh(
        args.path,
        args.name,
        scale=args.scale,
        units=args.units,
        mass=args.mass,
        split=args.split,
        tools_dir=args.tools_dir,
        keep_orientation=args.keep_orientation,
        dry_run=args.dry_run,
        preview=args.preview,
    )
    tool = plan.tool
    dims = " x ".join(f"{d * 100:.1f}" for d in tool.dimensions)
    made = f"{dims} cm, {tool.num_convex_parts} convex parts, {tool.mass:g} kg"
    fused = f"; {plan.bodies} closed parts fused into one solid" if plan.bodies > 1 else ""
    if plan.dry_run:
        print(f"dry run: {tool.name} would be {made}{fused}; nothing written; preview: {plan.preview}")
        return 0
    print(f"imported {tool.name} ({made}{fused}) into {tool.directory}")
    if texts:
        path = add_free_descriptions(tool.name, texts, args.corpus_dir or user_corpus_dir())
        print(f"added {len(texts)} description(s) to {path}")
    else:
        print(f'note: {tool.name} has no descriptions yet; language-conditioned methods need some (--describe "TEXT")')
    return 0


def _tools_generate(args) -> int:
    from atla_ms.tools.generate import generate_library

    tools = generate_library(args.names or None)
    print(f"wrote {len(tools)} tools under {tools[0].directory.parent if tools else '-'}")
    return 0


# --- tasks ------------------------------------------------------------------------------------


def _tasks_list(args) -> int:
    from atla_ms.tasks import TASKS

    print(f"{'task':<8}{'environment':<16}{'action':<22}{'horizon':>8}  {'tool kg':>7}  views")
    for name, (env_id, spec) in TASKS.items():
        action = f"{len(spec.axes)}-D ({','.join(spec.axes)})"
        print(f"{name:<8}{env_id:<16}{action:<22}{spec.horizon:>8}  {spec.tool_mass:>7g}  {' + '.join(spec.views)}")
    return 0


def _print_episode(result) -> None:
    print(
        f"{result.task} with {result.tool} ({result.policy} policy): return {result.episode_return:.3f} "
        f"over {result.steps} steps, normalised return {result.normalized_return:.3f}, "
        f"final normalised reward {result.final_normalized_reward:.3f}, success {result.success}"
    )
    for label, path in (("video", result.video), ("image", result.image)):
        if path is not None:
            print(f"{label}: {path}")


def _tasks_demo(args) -> int:
    from atla_ms.tasks.demo import demo_episode

    image = args.image or (args.video.with_suffix(".png") if args.video else None)
    _print_episode(
        demo_episode(args.task, args.tool, policy=args.policy, seed=args.seed, video=args.video, image=image)
    )
    return 0


def _tasks_scripted(args) -> int:
    from atla_ms.tasks.demo import evaluate_scripted, write_scripted_csv
    from atla_ms.tools import tool_names

    tools = args.tools.split(",") if args.tools else tool_names(args.split)
    results = evaluate_scripted(args.task, tools, seeds=args.seeds)
    print(f"{'tool':<13}{'norm. return':>13}{'final norm. reward':>20}{'success':>9}")
    for r in results:
        print(f"{r.tool:<13}{r.normalized_return:>13.3f}{r.final_normalized_reward:>20.3f}{str(r.success):>9}")
    mean = lambda key: sum(getattr(r, key) for r in results) / len(results)  # noqa: E731
    print(
        f"{'mean':<13}{mean('normalized_return'):>13.3f}{mean('final_normalized_reward'):>20.3f}{mean('success'):>9.2f}"
    )
    if args.csv:
        write_scripted_csv(args.csv, results)
        print(f"wrote {args.csv}")
    return 0


def _split(value: str | None) -> tuple[str, ...] | None:
    return tuple(v.strip() for v in value.split(",") if v.strip()) if value else None


def _print_report(paths: dict) -> None:
    print()
    print(Path(paths["table"]).read_text())
    if "aggregates" in paths:
        print(Path(paths["aggregates"]).read_text())
    for key in ("report", "results", "curves", "intervals", "training"):
        if key in paths:
            print(f"{key}: {paths[key]}")


def _given(args, *names: str) -> dict:
    """The options the user gave (the parser's defaults are suppressed: each default is the
    config dataclass's own, written once)."""
    return {name: getattr(args, name) for name in names if hasattr(args, name)}


def _experiment_config(args, **fixed):
    from atla_ms.eval.experiment import ExperimentConfig

    given = _given(
        args,
        *("task", "seeds", "budget", "ablation", "rollout_workers", "eval_seeds", "obs", "eval_episodes"),
        *("concurrent_runs", "max_failures"),
    )
    for name in ("methods", "tools", "test_tools"):
        if getattr(args, name, None):
            given[name] = _split(getattr(args, name))
    return ExperimentConfig(**{**given, **fixed})


def _experiment(args) -> int:
    from atla_ms.eval.experiment import run_experiment

    exp = _experiment_config(args)
    out = Path(args.out or f"runs/experiments/{exp.task}-{exp.budget}{'-' + exp.ablation if exp.ablation else ''}")
    _print_report(run_experiment(exp, out))
    return 0


def _edited_tools(ablation: str | None) -> tuple[str, ...] | None:
    """The tool a description ablation edits: what ``evaluate`` adapts by default with it."""
    if ablation is None:
        return None
    from atla_ms.learners.config import CORPUS_EDITS

    return tuple(sorted({e.tool for e in CORPUS_EDITS[ablation]}))


def _evaluate(args) -> int:
    from atla_ms.eval.experiment import evaluate_runs
    from atla_ms.eval.protocol import AdaptationProtocol
    from atla_ms.runtime import RuntimeConfig

    if args.seeds < 1:
        raise UserError(f"--seeds must be 1 or more, not {args.seeds}")
    protocol = AdaptationProtocol(
        **_given(
            args,
            *("iterations", "eval_episodes", "eval_every", "eval_set"),
            *("fresh_optimizers", "warmup_transitions", "adapt_lr", "critic_first_transitions", "critic_anchor"),
            "description_ablation",
        ),
        episodes_per_iteration=args.episodes,
        tools=_split(args.tools) or _edited_tools(getattr(args, "description_ablation", None)),
        eval_seeds=tuple(range(args.seeds)),
    )
    out = Path(args.out or args.run_dirs[0] / "eval")
    workers = getattr(args, "rollout_workers", RuntimeConfig.rollout_workers)
    _print_report(evaluate_runs(args.run_dirs, protocol, out, workers, again=args.again))
    return 0


def _report(args) -> int:
    from atla_ms.eval.report import combine_reports

    paths = combine_reports(args.dirs, args.out, args.title or "", args.task)
    print(Path(paths["table"]).read_text())
    if "questions" in paths:
        print(Path(paths["questions"]).read_text())
    for key in ("final", "first", "aggregates", "questions", "results", "curves", "intervals"):
        if key in paths:
            print(f"{key}: {paths[key]}")
    return 0


def _video(args) -> int:
    from atla_ms.eval.video import video

    out = args.out or args.run_dir / f"{args.tool}{'-adapted' if args.adapted else ''}.mp4"
    path, total = video(args.run_dir, args.tool, out, adapted=args.adapted, iterations=args.iterations)
    print(f"{args.tool} ({'after' if args.adapted else 'before'} adaptation): return {total:.3f}; video: {path}")
    return 0


def _adapt(args) -> int:
    from atla_ms.eval.video import adapt_user_tool
    from atla_ms.learners.adaptation import EvaluationPlan

    plan = EvaluationPlan(episodes=getattr(args, "eval_episodes", EvaluationPlan.episodes))

    r = adapt_user_tool(
        args.run_dir,
        args.mesh,
        args.describe or [],
        name=args.name,
        scale=args.scale,
        mass=args.mass,
        iterations=args.iterations,
        plan=plan,
    )
    print(f"adapted to {r.tool}: exploration returns per iteration " + ", ".join(f"{x:.2f}" for x in r.curve.returns))
    points = ", ".join(f"{u}: {x:.2f}" for u, x in zip(r.curve.eval_updates, r.curve.eval_returns))
    print(f"deterministic return (mean of {len(r.before_returns)} episodes, same starts) after N rounds: {points}")
    print(
        f"before {r.before_return:.2f}, after {r.after_return:.2f}: change "
        f"{r.after_return - r.before_return:+.2f} +- {r.change_stderr:.2f} (standard error over the paired starts; "
        "the paper's reward units)"
    )
    if r.worse_after:
        print(
            "note: adaptation lowered the return on this tool; the trained policy (best.pt) did better. "
            "At small budgets a few hundred transitions can pull a policy down (docs/results.md, "
            "'Adaptation that unlearns')"
        )
    print(
        f"{r.tool} stays in your tool library, test split ({r.tool_dir}): experiments and evaluations "
        "that take the test split by default include it; delete that folder to leave it out"
    )
    for label, path in (
        ("checkpoint", r.checkpoint),
        ("curve", r.plot),
        ("video before (one episode)", r.before),
        ("video after (one episode)", r.after),
    ):
        print(f"{label}: {path}")
    return 0


def _quickstart(args) -> int:
    """The main job: a short ATLA meta-training on pushing, then adaptation to the test tools."""
    from atla_ms.eval.experiment import run_experiment

    exp = _experiment_config(args, task="push", methods=("atla",), seeds=1, budget=args.budget)
    print(
        f"quickstart: ATLA meta-training on the pushing task (budget '{exp.budget}'), "
        f"then adaptation to each test tool; everything goes to {args.run_dir}/"
    )
    _print_report(run_experiment(exp, Path(args.run_dir)))
    return 0


# --- language ---------------------------------------------------------------------------------


def _corpus(args):
    from atla_ms.language.corpus import Corpus

    return Corpus.load(user_dir=args.corpus_dir)


def _language_embed(args):
    from atla_ms.language.embeddings import cache_path, embed_corpus
    from atla_ms.language.encoder import TextEncoder

    corpus = _corpus(args)
    encoder = TextEncoder(args.encoder, pooling=args.pooling)
    path = cache_path(corpus, encoder.key, args.cache_dir)
    hit = path.exists()
    table = embed_corpus(corpus, encoder, cache_dir=args.cache_dir, batch_size=args.batch_size)
    print(
        f"{'cache hit' if hit else 'embedded'}: {len(table.ids)} descriptions of {len(set(table.tools))} tools, "
        f"{table.dim}-d ({encoder.key}) in {path}"
    )
    return table


def _language_embed_cmd(args) -> int:
    _language_embed(args)
    return 0


def _language_stats(args) -> int:
    from atla_ms.language.embeddings import cache_path
    from atla_ms.language.encoder import resolve_spec

    corpus = _corpus(args)
    spec = resolve_spec(args.encoder, args.pooling)
    counts = {t: len(corpus.descriptions(t)) for t in corpus.tools()}
    path = cache_path(corpus, spec.key, args.cache_dir)
    print(f"tools: {len(counts)}")
    print(
        f"descriptions per tool: min {min(counts.values())}, max {max(counts.values())}, total {sum(counts.values())}"
    )
    print(
        f"encoder: {spec.model} ({spec.pooling} pooling"
        f"{f', {spec.layers} layers' if spec.layers else ''}"
        f"{f', projected to {spec.project_to}-d' if spec.project_to else ''})"
    )
    print(f"corpus digest: {corpus.digest()}")
    print(f"cache: {path} ({'present' if path.exists() else 'not built yet: run atla-ms language embed'})")
    return 0


def _language_tsne(args) -> int:
    from atla_ms.language.tsne import plot_tsne
    from atla_ms.tools import tool_names

    table = _language_embed(args)
    out = plot_tsne(table, args.out, per_tool=args.per_tool, test_tools=set(tool_names("test")))
    print(f"wrote {out}")
    return 0


def _language_generate(args) -> int:
    from atla_ms.language.corpus import build_builtin_corpus

    paths = build_builtin_corpus()
    print(f"wrote {len(paths)} corpus files under {paths[0].parent if paths else '-'}")
    return 0


def _language_describe(args) -> int:
    from atla_ms.language.corpus import Corpus, add_paragraphs, user_corpus_dir
    from atla_ms.language.describe import EndpointConfig, generate_paragraphs

    config = EndpointConfig.from_env(
        args.base_url, args.model, args.api_key, timeout=args.timeout, retries=args.retries
    )
    corpus = Corpus.load(user_dir=args.corpus_dir)
    name = corpus.text(args.tool).name if args.tool in corpus.tools() else (args.name or f"a {args.tool}")
    features = [f.strip() for f in args.features.split(",") if f.strip()]
    answers = generate_paragraphs(config, name, features, args.n)
    target = args.corpus_dir or user_corpus_dir()
    for feature, paragraphs in answers.items():
        path = add_paragraphs(args.tool, feature, paragraphs, target, name=name)
    print(f"added {sum(len(p) for p in answers.values())} paragraph(s) for {args.tool} to {path}")
    return 0


def _train(args) -> int:
    """``atla-ms train``: its options are the typed TrainConfig and RuntimeConfig (tyro)."""
    from atla_ms.train_command import train_command

    return train_command(args.train_args)


def _doctor(args) -> int:
    from atla_ms import doctor

    return doctor.main(quiet=args.quiet)


# --- parser -----------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="atla-ms",
        description="Language-conditioned meta-learning of robot tool manipulation (ATLA) on ManiSkill3 and Ray.",
    )
    groups = parser.add_subparsers(dest="group", required=True, metavar="COMMAND")

    tools = groups.add_parser("tools", help="the tool library: list, preview, import meshes")
    tool_cmds = tools.add_subparsers(dest="command", required=True, metavar="ACTION")
    tools_dir_help = "user tool directory (default: $ATLA_MS_TOOLS_DIR or the user data dir)"

    p = tool_cmds.add_parser("list", help="list tools with split, size, mass and convex part count")
    p.add_argument("--split", choices=options(Split), help="only tools of this split")
    p.add_argument("--tools-dir", type=Path, help=tools_dir_help)
    p.set_defaults(handler=_tools_list)

    p = tool_cmds.add_parser("show", help="write a PNG preview of a tool and its convex parts")
    p.add_argument("name")
    p.add_argument("--out", help="PNG path (default: NAME.png)")
    p.add_argument("--tools-dir", type=Path, help=tools_dir_help)
    p.set_defaults(handler=_tools_show)

    p = tool_cmds.add_parser("import", help="turn a mesh file (OBJ, STL, PLY, GLB, ...) into a tool")
    p.add_argument("path", type=Path)
    p.add_argument("--name", required=True, help="tool name: lower-case letters, digits, '-', '_'")
    p.add_argument("--scale", type=float, help="metres per file unit (0.001 for a file in mm; default 1)")
    p.add_argument("--units", choices=("mm", "cm", "m", "in"), help="the file's units (instead of --scale)")
    p.add_argument("--dry-run", action="store_true", help="print what would be made and write a preview PNG, no tool")
    p.add_argument("--preview", type=Path, help="where --dry-run writes the preview (default: NAME-preview.png)")
    p.add_argument("--mass", type=float, default=0.3, help="real-world mass in kg (tasks may override)")
    p.add_argument("--split", choices=options(Split), default="train")
    p.add_argument(
        "--keep-orientation",
        action="store_true",
        help="use the file's orientation (z up) instead of its most stable resting pose",
    )
    p.add_argument("--describe", action="append", metavar="TEXT", help="a description of the tool (repeatable)")
    p.add_argument("--describe-file", type=Path, help="a text file with one description per line")
    p.add_argument(
        "--corpus-dir", type=Path, help="user corpus directory (default: $ATLA_MS_CORPUS_DIR or the user data dir)"
    )
    p.add_argument("--tools-dir", type=Path, help=tools_dir_help)
    p.set_defaults(handler=_tools_import)

    p = tool_cmds.add_parser("generate", help="regenerate the built-in library under assets/tools (developers)")
    p.add_argument("names", nargs="*", help="only these tools")
    p.set_defaults(handler=_tools_generate)

    tasks = groups.add_parser("tasks", help="the four ManiSkill tool tasks: list, demo episodes")
    task_cmds = tasks.add_subparsers(dest="command", required=True, metavar="ACTION")
    p = task_cmds.add_parser("list", help="the tasks with their action dims, horizons and views")
    p.set_defaults(handler=_tasks_list)
    p = task_cmds.add_parser("demo", help="record one episode with a scripted or random policy")
    p.add_argument("--task", required=True, choices=options(TaskName))
    p.add_argument("--tool", required=True)
    p.add_argument("--policy", choices=("scripted", "random"), default="scripted")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--video", type=Path, help="write an MP4 of the episode here")
    p.add_argument("--image", type=Path, help="write the last frame as PNG here (default: beside the video)")
    p.set_defaults(handler=_tasks_demo)

    p = task_cmds.add_parser("scripted", help="run the scripted policy over tools and report per-tool returns")
    p.add_argument("--task", required=True, choices=options(TaskName))
    p.add_argument("--split", choices=options(Split), default="train")
    p.add_argument("--tools", help="comma-separated tool names (default: the whole split)")
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--csv", type=Path, help="also write the per-episode figures here")
    p.set_defaults(handler=_tasks_scripted)

    language = groups.add_parser("language", help="descriptions, encoder, embedding cache, t-SNE")
    lang_cmds = language.add_subparsers(dest="command", required=True, metavar="ACTION")

    def corpus_options(p, encoder: bool = True):
        p.add_argument(
            "--corpus-dir", type=Path, help="user corpus directory (default: $ATLA_MS_CORPUS_DIR or the user data dir)"
        )
        if encoder:
            p.add_argument(
                "--encoder",
                default="minilm",
                help="minilm (default, offline), minilm-tiny (offline BERT-Tiny stand-in), bert-base, bert-tiny, "
                "or a Hugging Face id / local folder",
            )
            p.add_argument("--pooling", choices=("mean", "cls"), help="override the encoder's pooling")
            p.add_argument(
                "--cache-dir",
                type=Path,
                help="embedding cache (default: $ATLA_MS_CACHE_DIR/embeddings or the user cache dir)",
            )
            p.add_argument("--batch-size", type=int, default=64)

    p = lang_cmds.add_parser("embed", help="embed the whole corpus once and cache the table")
    corpus_options(p)
    p.set_defaults(handler=_language_embed_cmd)
    p = lang_cmds.add_parser("stats", help="tools, descriptions per tool, encoder, dimension, cache path")
    corpus_options(p)
    p.set_defaults(handler=_language_stats)
    p = lang_cmds.add_parser("tsne", help="PCA-50 + t-SNE picture of the embeddings, one colour per tool")
    corpus_options(p)
    p.add_argument("--out", type=Path, default=Path("tsne.png"))
    p.add_argument("--per-tool", type=int, default=100, help="descriptions drawn per tool (seeded)")
    p.set_defaults(handler=_language_tsne)
    p = lang_cmds.add_parser("generate", help="rewrite assets/descriptions from the authored facts (developers)")
    p.set_defaults(handler=_language_generate)
    p = lang_cmds.add_parser("describe", help="ask an OpenAI-compatible endpoint for descriptions (the paper's prompt)")
    p.add_argument("--tool", required=True)
    p.add_argument("--name", help='how to name the tool in the prompt (default: the corpus\'s, or "a TOOL")')
    p.add_argument("--n", type=int, default=10, help="answers per feature")
    p.add_argument("--features", default="shape,geometry,common use,purpose")
    p.add_argument("--base-url", help="default: $ATLA_MS_LLM_BASE_URL or $OPENAI_BASE_URL")
    p.add_argument("--model", help="default: $ATLA_MS_LLM_MODEL")
    p.add_argument("--api-key", help="default: $ATLA_MS_LLM_API_KEY or $OPENAI_API_KEY (never printed)")
    p.add_argument("--timeout", type=float, default=30.0)
    p.add_argument("--retries", type=int, default=3)
    corpus_options(p, encoder=False)
    p.set_defaults(handler=_language_describe)

    p = groups.add_parser(
        "train", help="meta-train (or train a baseline) on Ray or in-process; --help for every option", add_help=False
    )
    p.set_defaults(handler=_train)

    # Options whose default is a config dataclass's are suppressed here (argparse.SUPPRESS):
    # the handler passes on what was given, and the dataclass supplies the rest.
    unset = argparse.SUPPRESS
    p = groups.add_parser("evaluate", help="adapt runs to the test tools; results.csv, table, curves")
    p.add_argument("run_dirs", nargs="+", type=Path)
    p.add_argument("--iterations", type=int, default=unset, help="B_nu adaptation iterations (default: 10)")
    p.add_argument("--episodes", type=int, help="episodes per iteration (default: the run's)")
    p.add_argument("--tools", help="comma-separated tools (default: the test split)")
    p.add_argument("--seeds", type=int, default=1, help="adaptation seeds per run")
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=unset,
        help="deterministic episodes per evaluation point (default: 40; 0: none)",
    )
    p.add_argument("--eval-every", type=int, default=unset, help="updates between evaluation points (default: 5)")
    p.add_argument("--eval-set", type=int, default=unset, help="which fixed sample of evaluation starts (default: 0)")
    p.add_argument("--fresh-optimizers", action="store_true", default=unset, help="Alg. 2 variant: Adam afresh")
    p.add_argument(
        "--warmup-transitions", type=int, default=unset, help="Alg. 2 variant: no update before N transitions"
    )
    p.add_argument(
        "--description-ablation",
        default=unset,
        choices=options(DescriptionAblation),
        help="adapt the edited test tool with its descriptions edited as the paper's Fig. 5 (rows: METHOD (ABLATION))",
    )
    p.add_argument(
        "--critic-first-transitions",
        type=int,
        default=unset,
        help="Alg. 2 variant: the actor waits until N transitions while the critic learns",
    )
    p.add_argument(
        "--critic-anchor",
        type=float,
        default=unset,
        help="Alg. 2 variant: weight of an L2 pull of the critic towards the trained weights (default: 0, none)",
    )
    p.add_argument(
        "--adapt-lr",
        type=float,
        default=unset,
        help="Alg. 2 variant: base learning rate while adapting (default: the run's)",
    )
    p.add_argument(
        "--out",
        type=Path,
        help="report folder, each run's curves under OUT/runs (default: RUN_DIR/eval); the runs' own eval.json stay",
    )
    p.add_argument(
        "--again",
        action="store_true",
        help="adapt every run anew (default: a run already adapted into OUT with this protocol is read back)",
    )
    workers_help = "Ray rollout workers (default: 2); 0 works in-process"
    p.add_argument("--rollout-workers", type=int, default=unset, help=workers_help)
    p.set_defaults(handler=_evaluate)

    p = groups.add_parser("experiment", help="train and evaluate methods x seeds into one report (resumable)")
    p.add_argument("--task", default=unset, choices=options(TaskName), help="(default: push)")
    p.add_argument("--methods", help="comma-separated (default: atla,at,sac-la,sac)")
    p.add_argument("--seeds", type=int, default=unset, help="training seeds per method (default: 3)")
    p.add_argument("--budget", default=unset, choices=options(Budget), help="(default: small)")
    p.add_argument(
        "--ablation",
        default=unset,
        choices=options(Ablation),
        help="train every run with this ablation; name only the methods it applies to (e.g. --methods atla)",
    )
    p.add_argument("--obs", default=unset, choices=options(ObsMode), help="(default: state)")
    p.add_argument("--tools", help="training tools (default: the train split)")
    p.add_argument("--test-tools", help="adaptation tools (default: the test split)")
    p.add_argument("--rollout-workers", type=int, default=unset, help=workers_help)
    p.add_argument("--eval-seeds", type=int, default=unset, help="adaptation runs per run and test tool (default: 1)")
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=unset,
        help="deterministic episodes per evaluation point (default: the budget's)",
    )
    p.add_argument(
        "--concurrent-runs",
        type=int,
        default=unset,
        help="runs at once, as Ray Tune trials in their own placement groups (default: 1, one after another)",
    )
    p.add_argument(
        "--max-failures",
        type=int,
        default=unset,
        help="with concurrent runs: retries of a run whose node died, from its last checkpoint (default: 2)",
    )
    p.add_argument("--out", help="report folder (default: runs/experiments/TASK-BUDGET)")
    p.set_defaults(handler=_experiment)

    p = groups.add_parser("report", help="one table and plot from several experiments' or evaluations' results.csv")
    p.add_argument(
        "dirs",
        nargs="+",
        type=Path,
        help="folders holding a results.csv (experiment reports, RUN_DIR/eval), or such CSV files themselves",
    )
    p.add_argument(
        "--out",
        type=Path,
        required=True,
        help="folder for table.md (best), table_final.md, table_first.md, results.csv, curves.png",
    )
    p.add_argument("--title", help="title of the curves plot")
    p.add_argument(
        "--task",
        choices=options(TaskName),
        help="the task the results are on: adds the paper's Table A3 rows and its direction for each question",
    )
    p.set_defaults(handler=_report)

    p = groups.add_parser("video", help="record an episode of a run's policy, before or after adaptation")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--tool", required=True)
    p.add_argument("--adapted", action="store_true", help="adapt to the tool first (B_nu iterations)")
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--out", type=Path)
    p.set_defaults(handler=_video)

    p = groups.add_parser("adapt", help="your own tool: import a mesh, describe it, adapt a trained policy to it")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--mesh", type=Path, required=True)
    p.add_argument("--describe", action="append", metavar="TEXT", help="a description of the tool (repeatable)")
    p.add_argument("--name", help="tool name (default: from the file name)")
    p.add_argument("--scale", type=float, default=1.0)
    p.add_argument("--mass", type=float, default=0.3)
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=unset,
        help="deterministic episodes that measure the return before and after adapting (default: 40)",
    )
    p.set_defaults(handler=_adapt)

    p = groups.add_parser(
        "quickstart", help="the main job: short ATLA meta-training on pushing + adaptation to the test tools"
    )
    p.add_argument("--run-dir", default="runs/quickstart")
    p.add_argument("--budget", default="quick", choices=options(Budget), help="(default: quick)")
    p.add_argument("--tools", help="training tools (default: the train split)")
    p.add_argument("--test-tools", help="adaptation tools (default: the test split)")
    p.add_argument("--rollout-workers", type=int, default=unset, help=workers_help)
    p.set_defaults(handler=_quickstart)

    p = groups.add_parser("doctor", help="print versions and check that SAPIEN can render here")
    p.add_argument("--quiet", action="store_true", help="print one line unless something is wrong")
    p.set_defaults(handler=_doctor)

    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(sys.argv[1:] if argv is None else argv)
    if args.handler is _train:
        args.train_args = rest  # train's own typed parser (tyro) reads them
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        return args.handler(args)
    except (UserFacingError, FileExistsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
