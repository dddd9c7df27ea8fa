# Where wirecal finds its columns in 3D_UR5_uncalibrated_grid_cleaned.csv (README.md), with
# the calibration/validation halves: `wirecal calibrate ... --columns columns-grid.yaml` (or
# the same mapping inline, docs/real-data-ur5.md).
# The files declare no units: give --length-unit mm --angle-unit deg.
q1: joint_1
q2: joint_2
q3: joint_3
q4: joint_4
q5: joint_5
q6: joint_6
# measured TCP = target - dif (the column names' reading; the source does not state the sign)
x: x_t - x_dif
y: y_t - y_dif
z: z_t - z_dif
point: step_order
# every other grid pose is a validation pose (odd step_order), so both halves cover the
# workspace; the 20 random poses of the other file are all used by `wirecal evaluate`
validation: "step_order % 2"
