"""DexYCB: reading human grasp demonstrations in the dex-ycb-toolkit layout.

``loader`` reads one sequence into a :class:`DexYCBSequence` (world frame);
``schema`` holds the dataset's constants (YCB class ids, MANO joint order) and
the writer used to build sequences in the same layout (tests, synthetic demos).
"""
from herd_robosuite.demos.dexycb.schema import MANO_JOINTS, YCB_CLASSES, ycb_class_of_id, ycb_id_of_class  # noqa: F401
from herd_robosuite.demos.dexycb.loader import DEFAULT_FPS, DexYCBFormatError, DexYCBSequence, load_sequence  # noqa: F401
