"""Generate hearth/msgs/v1/*_pb2.py(i) from proto/hearth/v1/*.proto with the pinned grpcio-tools.

    python -m hearth.msgs.generate           # regenerate the committed code
    python -m hearth.msgs.generate --check   # regenerate into a temp dir; exit 1 if it differs

Import layout (the choice, and why): protoc names each file by its path under the include root,
`hearth/v1/x.proto`, and emits `from hearth.v1 import x_pb2`. We keep that file name (it is the
schema identity recorded in MCAP files and in the descriptor pool) but place the Python modules in
`hearth/msgs/v1/` and rewrite exactly those import lines to `from hearth.msgs.v1 import x_pb2`.
A bare `hearth.v1` package would collide with our own `hearth` package.
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PROTO_ROOT = ROOT / "proto"
PROTO_DIR = PROTO_ROOT / "hearth" / "v1"
OUT_DIR = Path(__file__).resolve().parent / "v1"
PINNED_GRPCIO_TOOLS = "1.86.0"

_IMPORT = re.compile(r"^from hearth\.v1 import ", re.MULTILINE)
_INIT = '"""Generated protobuf modules for package hearth.v1 (see hearth/msgs/generate.py)."""\n'


def _protoc(out: Path) -> None:
    try:
        import grpc_tools
        from grpc_tools import protoc
    except ImportError:
        sys.exit("hearth.msgs.generate needs grpcio-tools: pip install -e '.[dev]'")
    version = getattr(grpc_tools, "__version__", None)
    if version is None:
        from importlib.metadata import version as _v
        version = _v("grpcio-tools")
    if version != PINNED_GRPCIO_TOOLS:
        sys.exit(f"grpcio-tools {version} installed, {PINNED_GRPCIO_TOOLS} pinned (pyproject.toml dev)")
    protos = sorted(PROTO_DIR.glob("*.proto"))
    if not protos:
        sys.exit(f"no .proto files in {PROTO_DIR}")
    include = Path(protoc.__file__).parent / "_proto"  # google/protobuf/*.proto shipped with grpcio-tools
    args = ["protoc", f"-I{PROTO_ROOT}", f"-I{include}", f"--python_out={out}", f"--pyi_out={out}"]
    args += [str(p.relative_to(PROTO_ROOT)) for p in protos]
    cwd = Path.cwd()
    try:
        os.chdir(PROTO_ROOT)  # relative proto paths keep the generated code machine-independent
        rc = protoc.main(args)
    finally:
        os.chdir(cwd)
    if rc != 0:
        sys.exit(f"protoc failed (exit {rc})")


def generate(out_dir: Path) -> list[Path]:
    """Write the generated modules (imports rewritten) and an __init__.py into out_dir."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        _protoc(Path(tmp))
        written = []
        for src in sorted((Path(tmp) / "hearth" / "v1").iterdir()):
            text = _IMPORT.sub("from hearth.msgs.v1 import ", src.read_text())
            dst = out_dir / src.name
            dst.write_text(text)
            written.append(dst)
    (out_dir / "__init__.py").write_text(_INIT)
    return written + [out_dir / "__init__.py"]


def _generated_files(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted(folder.glob("*.py*")) if p.is_file()}


def check(committed_dir: Path = OUT_DIR) -> list[str]:
    """Problems found comparing the committed code with a fresh generation (empty = up to date)."""
    with tempfile.TemporaryDirectory() as tmp:
        generate(Path(tmp))
        fresh, committed = _generated_files(Path(tmp)), _generated_files(committed_dir)
    problems = []
    for name in sorted(set(fresh) | set(committed)):
        if name not in committed:
            problems.append(f"missing: hearth/msgs/v1/{name}")
        elif name not in fresh:
            problems.append(f"stale (no .proto generates it): hearth/msgs/v1/{name}")
        elif fresh[name] != committed[name]:
            diff = difflib.unified_diff(committed[name].splitlines(), fresh[name].splitlines(),
                                        f"committed/{name}", f"generated/{name}", lineterm="", n=1)
            problems.append(f"differs: hearth/msgs/v1/{name}\n" + "\n".join(list(diff)[:20]))
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hearth.msgs.generate", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true",
                        help="do not write; fail if the committed code differs from a fresh generation")
    args = parser.parse_args(argv)
    if args.check:
        problems = check()
        for p in problems:
            print(p, file=sys.stderr)
        if problems:
            print("generated code is out of date: run `make proto` and commit", file=sys.stderr)
            return 1
        print(f"hearth/msgs/v1 matches proto/hearth/v1 ({len(list(PROTO_DIR.glob('*.proto')))} files)")
        return 0
    if OUT_DIR.exists():
        shutil.rmtree(OUT_DIR)
    for path in generate(OUT_DIR):
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
