"""The run directory: what a training run leaves behind, and the checks before reusing one.

config.json        the full Config
rulebook.<ext>     the rulebook text trained with, and rulebook.sha256 its hash
training.jsonl     one JSON record per finished episode
checkpoint.pt      the latest checkpoint (agent, optimisers, buffer, noise, RNG states)
best.pt            with eval_every: the checkpoint of the best evaluation during training
evaluations.json   with eval_every: every evaluation during training, and the best
training.png       the paper's Fig. 5 curves
evaluation.json / evaluation.md / trajectories-MAP.png   written by `fuzzynav evaluate`
"""

from __future__ import annotations

import json
from pathlib import Path

from agents.checkpoint import FILENAME as CHECKPOINT
from agents.checkpoint import sha256_text
from fuzzyc.atomic import make_folder, write_text_atomic

CONFIG = "config.json"
LOG = "training.jsonl"
CURVES = "training.png"
RULEBOOK_HASH = "rulebook.sha256"
BEST = "best.pt"
EVALUATIONS = "evaluations.json"
OUR_FILES = (CONFIG, LOG, CHECKPOINT, CURVES, RULEBOOK_HASH, BEST, EVALUATIONS, "evaluation.json", "evaluation.md")


class RunDirError(RuntimeError):
    """A run directory that cannot be used as asked; one line for the CLI."""


def prepare_new(out: Path, force: bool) -> None:
    """Create `out`, refusing a non-empty one unless forced (then only our own files go)."""
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {out} exists and is not a directory")
    make_folder(out, option="--out")  # a clear line if it cannot be created or written
    if any(out.iterdir()):
        if not force:
            raise RunDirError(f"--out {out} is not empty; use --resume {out} to continue or --force to start over")
        for path in out.iterdir():
            if _ours(path):
                path.unlink()


def _ours(path: Path) -> bool:
    return path.name in OUR_FILES or path.name.startswith(
        ("rulebook.", "trajectories-", ".checkpoint.pt.", ".best.pt.")
    )


def discard_new(out: Path) -> None:
    """Undo `prepare_new` and what followed it when a new run fails before it trains (its env
    cannot be made, say): our files go, and the directory if that leaves it empty, so the same
    command can run again without --force. Anything else in it stays."""
    if not out.is_dir():
        return
    for path in out.iterdir():
        if path.is_file() and _ours(path):
            path.unlink()
    if not any(out.iterdir()):
        out.rmdir()


def write_json(path: Path, data) -> None:
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def store_rulebook(out: Path, rulebook: str | Path) -> tuple[Path, str]:
    """Copy the rulebook's text into the run directory; return the copy and its sha256."""
    source = Path(rulebook)
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as error:
        raise RunDirError(f"cannot read rulebook {source}: {error.strerror}") from None
    copy = out / ("rulebook" + (source.suffix or ".txt"))
    if copy.resolve() != source.resolve():
        for old in out.glob("rulebook.*"):  # one rulebook per run: the one in use
            if old.name != RULEBOOK_HASH:
                old.unlink()
        write_text_atomic(copy, text)
    digest = sha256_text(text)
    write_text_atomic(out / RULEBOOK_HASH, f"{digest}  {copy.name}\n")
    return copy, digest


def stored_rulebook(run: Path) -> Path | None:
    copies = sorted(p for p in run.glob("rulebook.*") if p.name != RULEBOOK_HASH)
    return copies[0] if copies else None


def rulebook_for(
    run: Path, trained_hash: str | None, override: str | None
) -> tuple[str | None, str | None, str | None]:
    """Pick the rulebook to rebuild the env with: `override` if given (a differing hash is then
    allowed and reported), else the run's stored copy, which must still hash as trained.

    Returns (path, sha256, note)."""
    if override is not None:
        try:
            text = Path(override).read_text(encoding="utf-8")
        except OSError as error:
            raise RunDirError(f"cannot read rulebook {override}: {error.strerror}") from None
        digest = sha256_text(text)
        note = None
        if trained_hash and digest != trained_hash:
            note = (
                f"note: {override} differs from the rulebook this agent was trained with "
                f"(sha256 {trained_hash[:12]}...)"
            )
        return str(override), digest, note
    if trained_hash is None:
        return None, None, None
    copy = stored_rulebook(run)
    if copy is None:
        raise RunDirError(f"{run} has no stored rulebook; pass --rulebook FILE")
    digest = sha256_text(copy.read_text(encoding="utf-8"))
    if digest != trained_hash:
        raise RunDirError(
            f"rulebook {copy} has sha256 {digest[:12]}... but the checkpoint was trained with "
            f"{trained_hash[:12]}...; pass --rulebook FILE to use another rulebook on purpose"
        )
    return str(copy), digest, None


def read_log(run: Path) -> list[dict]:
    path = run / LOG
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        if line.strip():
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                break  # a line cut by a crash: everything before it is good
    return records


def truncate_log(run: Path, episodes: int) -> list[dict]:
    """Keep the records up to the checkpoint's episode count (a crash may have logged more)."""
    records = [r for r in read_log(run) if r["episode"] <= episodes]
    write_text_atomic(run / LOG, "".join(json.dumps(r) + "\n" for r in records))
    return records
