"""Evaluating a checkpoint on a split (:mod:`.evaluate`) with the paper's error figures
(:mod:`.metrics`), its written report (:mod:`.report`) and its figures (:mod:`.figures`)."""
