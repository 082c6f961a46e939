# plc_bridge configuration. Every key is also a flag (`--plc-port 30001`; see --help), and flags
# override this file; `plc_bridge --config FILE --print-config` shows what is in effect.
# The protocol and the meaning of each state and timeout: docs/plc_protocol.md.
plc_address: 127.0.0.1       # the PLC (or plc_emulator / physics_node)
plc_port: 30001              # the PLC listens here and answers from here
local_address: 127.0.0.1     # the bridge's own socket
local_port: 30002            # the PLC answers to this port
lcm_url: "udpm://239.255.76.67:7667?ttl=0"
period_ms: 4.0               # command period
command_timeout: 0.1         # [s] command older than this: ramp to zero, drives kept enabled
feedback_timeout: 0.1        # [s] no valid feedback: fault (ramp, disable; latched until reset)
plc_timeout: 0.02            # [s] carried in every frame: the PLC stops (TIMEOUT) without frames
deceleration: 20.0           # [rad/s^2] of the fastest axis in every ramp (the others in ratio)
axis_limits: [30.0, 30.0, 6.0]  # [rad/s] left, right, platform; commands beyond: rejected
stop_periods: 10             # zero frames at least before the disable frame on SIGINT/SIGTERM
standstill_velocity: 0.05    # [rad/s] every measured axis rate below this: at rest (category 1
                             # stops hold zero, enabled, until then)
standstill_timeout: 0.5      # [s] ... or for this long at most (feedback lost: this long)
priority: 80                 # SCHED_FIFO priority of the loop
cpu: -1                      # pin the loop to this CPU (-1: no pinning)
cpu_dma_latency_us: 0        # PM QoS request, as cyclictest makes (-1: none)
realtime: best_effort        # best_effort: warn and run without; required: refuse to start
channel_command: ODD_AXIS_COMMAND
channel_feedback: ODD_AXIS_FEEDBACK
channel_status: ODD_BRIDGE_STATUS
