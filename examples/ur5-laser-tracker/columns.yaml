# Where wirecal finds its columns in the source files 3D_UR5_uncalibrated_*_cleaned.csv
# (README.md), every row as one pose: `wirecal evaluate ... --columns columns.yaml` (the grid
# with its calibration/validation halves: columns-grid.yaml).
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
