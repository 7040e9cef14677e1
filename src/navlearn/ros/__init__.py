"""ROS integration: the navigation node and the ROS sim (ROS 1, rospy) around rospy-free logic
(`core`, `convert`), and ROS 2 bags (MCAP) of episodes with `rosbags` (`bag`, `replay`).

rospy and rosbags are optional: only `node`, `sim_node` (rospy) and `bag`, `replay` (rosbags)
import them. `python -m navlearn.ros navigate|sim ...` is `navlearn ros navigate|sim ...`.
"""
