# physics_node's parameters (sim.launch loads them into its private namespace; docs/physics.md
# says what each does). The robot's masses and geometry come from ~params_file, the parameter
# set. Units: [s], [m], [N/m], [N s/m], [m/s per N], [rad/s^2], [deg].
step: 0.001                 # dWorldStep and the PLC cycle: the drives' loops run at 1 kHz
contact_stiffness: 1.0e+7   # each wheel's ground contact as a spring ...
contact_damping: 4.0e+4     # ... and damper: ODE's ERP and CFM follow from these and the step
mu_rolling: -1.0            # Coulomb friction along the rolling direction; < 0: the set's mu
mu_lateral: -1.0            # and across it
tyre_slip: 1.0e-5           # the tyres' slip per newton below the friction limit
max_speed: 20.0             # any body faster is an exploding simulation: the PLC reports FAULT
patches: []                 # floor regions of other friction: [{x_min, x_max, y_min, y_max, mu_rolling, mu_lateral}]
initial_pose: [0.0, 0.0, 0.0]  # platform axis x, y and heading theta_p in world
# initial_chassis_yaw: the chassis heading theta_c [rad]; defaults to initial_pose's heading
initial_caster_deg: -90.0   # beta: trailing the chassis when it pushes (as drive_node assumes)
deceleration: 20.0          # the PLC's own stop on TIMEOUT, fastest axis
caster_encoder: true        # report the caster angle with CASTER_VALID
address: 127.0.0.1          # the PLC's socket (port: from the launch file, 30001 by default)
# bridge_address, bridge_port: accept commands from there only (sim.launch sets the bridge's)
max_lag: 0.02               # behind the wall clock by more: steps are skipped, not raced
realtime_priority: 0        # SCHED_FIFO priority of the simulation thread; 0: none
publish_rate: 50.0          # ground_truth/odom, its tf and ground_truth/contacts
publish_tf: true            # world -> ground_truth/base_link
world_frame: world
base_frame: ground_truth/base_link
odom_frame: odom            # a static world -> odom at the start pose; "" for none
drop_fraction: 0.0          # fault injection: replies not sent
corrupt_fraction: 0.0       # fault injection: replies with a flipped bit
fault_seed: 1
