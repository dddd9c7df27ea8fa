# The UR5 of the laser-tracker data set (README.md): the nominal model its authors give,
# standard DH as published by Universal Robots, with the SMR 31.0 mm along the flange z axis.
# Same joints and axes as the built-in `ur5`; only the tool differs.
name: ur5-smr
source: "P. Jacobi (2025), pauljac7700/serial_robots_datasets, UR5/ (nominal model of the data)"
notes: >-
  Targets x_t, y_t, z_t of the data agree with this model to 0.09 mm (max over the grid);
  the difference is almost a constant -0.089 mm along base z.
convention: dh
length_unit: mm
angle_unit: deg
joints:
  - {name: base, a: 0, d: 89.159, alpha: 90, theta: 0}
  - {name: shoulder, a: -425.0, d: 0, alpha: 0, theta: 0}
  - {name: elbow, a: -392.25, d: 0, alpha: 0, theta: 0}
  - {name: wrist1, a: 0, d: 109.15, alpha: 90, theta: 0}
  - {name: wrist2, a: 0, d: 94.65, alpha: -90, theta: 0}
  - {name: wrist3, a: 0, d: 82.3, alpha: 0, theta: 0}
axes:
  - {name: q1, limits: [-360, 360]}
  - {name: q2, limits: [-360, 360]}
  - {name: q3, limits: [-360, 360]}
  - {name: q4, limits: [-360, 360]}
  - {name: q5, limits: [-360, 360]}
  - {name: q6, limits: [-360, 360]}
tool: [0, 0, 31.0]
