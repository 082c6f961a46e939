# plc_bridge configuration. Every key is also a flag (`--plc-port 30001`; see --help), and flags
# override this file; `plc_bridge --config FILE --print-config` shows what is in effect. The file
# and the flags are checked alike: a value outside its range (below, in brackets) stops the
# bridge with exit 2 naming it. The protocol and the meaning of each state and timeout:
# docs/plc_protocol.md (its "Configuration of the bridge" has the table: plc_bridge --print-schema).
plc_address: 127.0.0.1       # the PLC (or plc_emulator / physics_node) [an IPv4 address a.b.c.d]
plc_port: 30001              # the PLC listens here and answers from here [1, 65535]
local_address: 127.0.0.1     # the bridge's own socket [an IPv4 address a.b.c.d]
local_port: 30002            # the PLC answers to this port [1, 65535]
lcm_url: "udpm://239.255.76.67:7667?ttl=0"  # [udpm://GROUP:PORT[?ttl=N&recv_buf_size=B]]
period_ms: 4.0               # command period [0.5, 100] ms
command_timeout: 0.1         # command older: ramp to zero, drives kept enabled [0.001, 10] s
feedback_timeout: 0.1        # no valid feedback: fault (ramp, disable; latched) [0.001, 10] s
plc_timeout: 0.02            # in every frame: the PLC stops without frames [0.001, 10] s
deceleration: 20.0           # fastest axis in every ramp, the others in ratio (0, 1000] rad/s^2
acceleration: 50.0           # largest change of any axis while running (0, 10000] rad/s^2
axis_limits: [30.0, 30.0, 6.0]  # left, right, platform; commands beyond: rejected (0, 1000] rad/s
stop_periods: 10             # held zero frames at least before disabling on a signal [1, 10000]
standstill_velocity: 0.05    # every measured axis rate below this: at rest (category 1 stops hold
                             # zero, enabled, until then) (0, 100] rad/s
standstill_timeout: 0.5      # ... or for this long at most (feedback lost: this long) [0, 10] s
priority: 80                 # SCHED_FIFO priority of the loop [1, 99]
cpu: -1                      # pin the loop to this CPU of the machine (-1: none) [-1, 1023]
cpu_dma_latency_us: 0        # PM QoS request, as cyclictest makes (-1: none) [-1, 100000] us
realtime: best_effort        # [one of required, best_effort]: refuse to run without, or warn
channel_command: ODD_AXIS_COMMAND    # [1 to 63 printable characters, no spaces]; the three differ
channel_feedback: ODD_AXIS_FEEDBACK  # [1 to 63 printable characters, no spaces]
channel_status: ODD_BRIDGE_STATUS    # [1 to 63 printable characters, no spaces]
