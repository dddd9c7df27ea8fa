# q1 mapped twice: the first mapping would be lost
q1: joint_1
q2: joint_2
q1: joint_3
