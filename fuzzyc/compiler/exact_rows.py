"""Exact mode, general case (placeholder)."""
def tables(plan):
    return {}
def evaluate(S, tables, out):
    raise NotImplementedError
