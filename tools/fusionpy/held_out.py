"""The held-out splits' sequences as the acceptance criteria group them (experiments/holdout_criteria.py)
and the spread checks pool them (experiments/calibrate_spreads.py --check): one definition for both.
"""

# Group -> the sequence names of a held-out split in it (tools/make_kitti_split.sh's held-out parts).
GROUPS = {"city": ("07", "10"), "highway": ("01", "01-fast")}
