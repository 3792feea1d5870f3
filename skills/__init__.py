"""The paper's behaviours (grasp a blanket, cover a manikin, clean a limb) and scripted trials.

Not implemented yet (issue 4).
"""
