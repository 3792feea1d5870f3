"""Wrenches and robot state to motion: frames, guarded moves, the wiping law, safety.

Not implemented yet (issue 3). Pure logic: never imports torch.
"""
