"""Evaluating a checkpoint on a split (:mod:`.evaluate`) with the paper's error figures
(:mod:`.metrics`)."""
