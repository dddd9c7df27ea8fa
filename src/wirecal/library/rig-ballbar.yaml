# Telescoping ball-bar for the SE4300 palletizer (S9): the pivot ball sits in a magnetic cup
# on a stand 1.5 m in front of the robot (x axis of the base frame, at the height of the
# base origin), the robot carries the other ball as its tool point. One reading per pose:
# the bar's length between the ball centres, offset + scale * |TCP - pivot|.
# A long-stroke bar (0.5 m to 2 m) so that poses drawn over the workspace can be measured;
# a short-stroke bar (a Renishaw QC20's +-1 mm) needs poses planned on a sphere about the
# pivot. noise: 1 um reading noise (the class of a QC20 transducer).
kind: ballbar
name: ballbar
length_unit: mm
pivot: [1500.0, 0.0, 0.0]
offset: 0.0
scale: 1.0
range: [500.0, 2000.0]
reading: bar
noise:
  sigma: 0.001
  linearity: 0.0
  resolution: 0.0
