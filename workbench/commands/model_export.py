"""``workbench export``: the study's chosen model as a verified ``.wbm`` artefact or an ONNX graph.

The command imports what it uses inside its functions (start-up time of ``workbench --help``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from workbench.commands.console import say
from workbench.errors import ConfigError, UserError


def export_study_model(config, out: Path, key_file: Path | None = None, fmt: str = "wbm", run=None,
                       reuse: bool = False) -> Path | None:
    """Write the study's chosen model (its cached decision result) as a verified .wbm artefact
    (``fmt="onnx"``: an ONNX graph checked against ONNX Runtime, :mod:`workbench.deploy.onnx_export`).
    ``run``: the study's run already read back (``run-all``), else it is reopened from the store;
    ``reuse``: keep an existing .wbm written from the same decision, data, key and code
    (:mod:`workbench.deploy.up_to_date`).

    Returns None when the study has no decision stage; raises a UserError when it has one but no
    cached run.
    """
    from workbench.deploy.decision_export import export_decision
    from workbench.study import Study

    if "decision" not in config.stages:
        return None
    if run is None:
        try:
            run = Study(config).reopen()
        except UserError:
            run = None
    decision = run.results.get("decision") if run is not None else None
    if decision is None:
        raise UserError(
            f"no cached decision for study '{config.name}': run `workbench run {config.source_path}` first",
            source=config.source_path,
        )
    if fmt == "onnx":
        from workbench.deploy.onnx_export import export_onnx

        return export_onnx(out, decision, run.dataset, config=config)
    if not reuse:
        return export_decision(out, decision, run.dataset, config=config, key_file=key_file)
    from workbench.deploy import up_to_date
    from workbench.deploy.seal import resolve_key

    stamp = up_to_date.model_stamp(config, run.manifest, resolve_key(key_file))
    if up_to_date.is_current(out, stamp):
        return out
    path = export_decision(out, decision, run.dataset, config=config, key_file=key_file)
    up_to_date.record(path, stamp)
    return path


def cmd_export(args) -> int:
    from workbench.study import load_study

    config = load_study(args.study)
    fmt = getattr(args, "format", "wbm")
    out = Path(args.out) if args.out else Path("reports") / config.name / f"model.{fmt}"
    path = export_study_model(config, out, key_file=args.key_file, fmt=fmt)
    if path is None:
        raise ConfigError("the study has no 'decision' stage, so there is no chosen model to export",
                          source=str(args.study))
    if fmt == "onnx":
        say(args, f"ONNX model written: {path}  (load it with onnxruntime; input 'features', see the README)")
    else:
        say(args, f"model written: {path}  (use: workbench predict {path} --input FILE)")
    return 0


def add_export_parser(sub) -> None:
    """``export`` on the ``workbench`` sub-parsers."""
    ex = sub.add_parser("export", help="write the study's chosen model as a verified .wbm artefact")
    ex.add_argument("study", type=Path)
    ex.add_argument("--out", help="artefact path (default: reports/<study>/model.wbm or model.onnx)")
    ex.add_argument("--key-file", type=Path, help="sign the model with the key in this file (HMAC-SHA256; default: "
                    "$WORKBENCH_MODEL_KEY or $WORKBENCH_MODEL_KEY_FILE; none: an unkeyed integrity digest)")
    ex.add_argument("--format", choices=["wbm", "onnx"], default="wbm",
                    help="wbm: verified workbench artefact (default); onnx: ONNX graph for onnxruntime")
    ex.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    ex.set_defaults(func=cmd_export)
