"""The held-out splits' sequences, and their groups: as the acceptance criteria read them
(experiments/holdout_criteria.py), the spread checks pool them (experiments/calibrate_spreads.py
--check) and the docs' splits table lists them (fusionpy.doc_tables): one definition for all three.
"""

# Group -> the sequence names of a held-out split in it (tools/make_kitti_split.sh's held-out parts).
GROUPS = {"city": ("07", "10"), "highway": ("01", "01-fast")}
# Every sequence of a held-out split, in the order its tables list them.
SEQUENCES = ("01", "07", "10", "01-fast")
