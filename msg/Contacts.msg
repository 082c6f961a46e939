# physics_node's ground truth of the three wheel contacts: left, right, caster.
Header header             # frame_id: the world frame
WheelContact[] contacts
