"""What the two nodes do, without ROS: command validation, the com_ik controller (and the
sliced runner its long cold solves go on in), the simulated NAO and its servos, and log
throttling. The node executables (``com_ik_node.py``, ``nao_sim_driver.py``) wire these to
topics through ``ros``."""
