# unknown top-level key 'tcp' (the key is 'tool')
name: ur5-test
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
tcp: [0, 0, 100]
base: [0, 0, 0, 0, 0, 0]
