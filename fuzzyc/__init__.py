"""fuzzyc: fuzzy rulebooks as data."""
