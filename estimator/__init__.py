"""Images to wrenches: VFTS-Net, preprocessing, data, training, evaluation, filtering.

Not implemented yet (issues 5 and 6). The wrench estimate type it will produce is
:class:`robot_io.WrenchEstimate`.
"""
