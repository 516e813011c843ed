#!/usr/bin/python3
"""A TIAGo made of stock rospy, for the ROS bridge's tests.

Publishes /joint_states at 50 Hz (every joint of the robot, in a shuffled order, the arm at
fixed positions), good 640x480 bgr8 camera images at 5 Hz and, once, bad ones (wrong size,
encoding, truncated) and bad joint states (NaN, an arm joint missing). Records every
/arm_controller/command it receives. Controlled by files in DIR: when DIR/stop_joint_states
exists it stops publishing joint states (they go stale); when DIR/stop exists it writes
DIR/commands.json and exits.

usage: tiago_stub.py DIR
"""
import json
import math
import os
import random
import sys
import time

import rospy
from sensor_msgs.msg import Image, JointState
from trajectory_msgs.msg import JointTrajectory

DIR = sys.argv[1]
ARM = [f"arm_{i}_joint" for i in range(1, 8)]
OTHERS = ["torso_lift_joint", "head_1_joint", "head_2_joint", "gripper_left_finger_joint",
          "gripper_right_finger_joint", "wheel_left_joint", "wheel_right_joint"]
# arm_1 at 0.02 rad: inside the URDF limit (0) but below the soft limit (0.07).
Q = [0.02, -0.68, -3.109, 2.088, -1.12, -0.031, -2.0]

received = []


def on_command(msg):
    received.append({
        "t": time.time(),
        "joint_names": list(msg.joint_names),
        "points": [{"positions": list(p.positions),
                    "time_from_start": p.time_from_start.to_sec()} for p in msg.points],
    })


def joint_state(names, positions):
    m = JointState(name=names, position=positions, velocity=[0.0] * len(names),
                   effort=[0.0] * len(names))
    m.header.stamp = rospy.Time.now()
    return m


def robot_state():
    names = ARM + OTHERS
    positions = Q + [0.1] * len(OTHERS)
    order = list(range(len(names)))
    random.shuffle(order)
    return joint_state([names[i] for i in order], [positions[i] for i in order])


def image(width, height, encoding, size=None):
    m = Image(width=width, height=height, encoding=encoding, is_bigendian=0, step=width * 3)
    m.header.stamp = rospy.Time.now()
    n = width * height * 3 if size is None else size
    m.data = bytes((i * 7) % 251 for i in range(n))
    return m


def main():
    rospy.init_node("tiago_stub", disable_signals=True)
    rospy.Subscriber("/arm_controller/command", JointTrajectory, on_command, queue_size=1000)
    js = rospy.Publisher("/joint_states", JointState, queue_size=10)
    cam = rospy.Publisher("/xtion/rgb/image_raw", Image, queue_size=2)
    rate = rospy.Rate(50)
    tick = 0
    bad_sent = False
    while not os.path.exists(os.path.join(DIR, "stop")):
        if not os.path.exists(os.path.join(DIR, "stop_joint_states")):
            js.publish(robot_state())
        if tick % 10 == 0:
            cam.publish(image(640, 480, "bgr8"))
        if tick == 100 and not bad_sent:
            bad_sent = True
            for bad in (image(320, 240, "rgb8"), image(640, 480, "mono16"),
                        image(640, 480, "rgb8", size=1000)):
                cam.publish(bad)
                time.sleep(0.05)
            nan = list(Q)
            nan[3] = math.nan
            js.publish(joint_state(ARM, nan))
            js.publish(joint_state(ARM[:2] + ARM[3:], Q[:2] + Q[3:]))
        tick += 1
        rate.sleep()
    with open(os.path.join(DIR, "commands.json"), "w") as f:
        json.dump(received, f)


if __name__ == "__main__":
    main()
