"""Many targets at once: the paper's stance on numpy arrays (``paper_batch`` with ``rows``,
``constrained``, ``unreachable``), other stances by ``stance_batch``."""
