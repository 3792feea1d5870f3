"""The dataset reader's old home: its public names, re-exported from the modules that hold them now.

Layout and writer: :mod:`estimator.dataset_layout`; pairing: :mod:`estimator.pairing`; index:
:mod:`estimator.index`; splits: :mod:`estimator.splits`; tensors: :mod:`estimator.torch_dataset`.
"""

from .dataset_layout import (EFFORT_NAMES, RobotStateWarning, efforts_from_state, format_stem, load_wrench, parse_stem,
                             read_robot_state, write_sample)
from .index import DatasetIndex, scan_dataset, wrench_array
from .loss import loss_weight_c
from .pairing import (BAD_STEM, FT_WITHOUT_IMAGE, FT_WITHOUT_STATE, IMAGE_WITHOUT_FT, MISSING_FOLDER, NO_STATE_FOLDER,
                      PAIRING_RULES, STATE_WITHOUT_FT, UNEXPECTED_FILE, Sample, SessionIndex, scan_session)
from .splits import Splits, split_by_folder, split_by_session
from .torch_dataset import FTDataset, first_of_each, sample_seed

#: Every name imported above: the module's public names before the split.
__all__ = sorted(name for name in dir() if not name.startswith("_"))
