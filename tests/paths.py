"""Where tests find the repository, its shipped rulebooks and ../shared."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RULEBOOKS = REPO / "rulebooks"
SHARED = REPO.parent / "shared"
FIXTURES = SHARED / "fixtures"
MAPS = SHARED / "maps"
SHIPPED = sorted(p for p in RULEBOOKS.iterdir() if p.suffix in (".fz", ".yaml"))
