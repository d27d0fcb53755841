# dualarm run configuration (docs/run.md): every device of the real cell.
# Install as /etc/dualarm/dualarm.yaml; the systemd unit runs
#   dualarm run --config /etc/dualarm/dualarm.yaml
# Check it first without moving anything:  dualarm run --config FILE --check
#
# Relative paths (robot.model, cameras.*.calibration, object.file, object.tags, log.csv) are taken
# relative to the directory of this file. Unknown keys are an error; every error names the file
# and the field, e.g. "dualarm.yaml: ft.right.address: '...' is not a host:port".

robot:
  # The kinematic model: "builtin" (the Motoman SDA10 of docs/robot-model.md) or a YAML file in
  # that format (config/robots/sda10.yaml).
  model: builtin
  hsc:
    address: 192.168.255.1:50240   # the robot-side HSC bridge, host:port (required)
    local_port: 0                  # where the controller binds (0: any free port)
    link_timeout_ms: 2000          # start-up: refuse if no valid state within this [ms]
    interface: eth1                # the NIC facing the robot (optional; `dualarm doctor --config` checks it)
    loss_cycles: 20                # periods (2 ms) without a state before the link is lost (the robot's watchdog budget)

ft:
  # rdt: ATI Net F/T over UDP (left/right: address host[:port], port default 49152)
  # can: ATI NETCANOEM over SocketCAN (left/right: interface, base_id 0..0x7F, default 0x20)
  transport: rdt
  left:
    address: 192.168.1.10:49152
    mount_z_m: 0.0157              # sensor origin along the flange's z [m] (Mini45 on the flange)
    mount_yaw_deg: 0.0             # sensor x from the flange's x, about z [deg]
    tool_mass_kg: 0.12             # pad and adapter below the sensor [kg]: weigh yours
    tool_com_m: [0.0, 0.0, 0.03]   # its centre of mass in the sensor frame [m]
  right:
    address: 192.168.1.11:49152
    mount_z_m: 0.0157
    mount_yaw_deg: 0.0
    tool_mass_kg: 0.12
    tool_com_m: [0.0, 0.0, 0.03]
  counts_per_force: 1000000        # rdt: the sensor's counts per N (its configuration page)
  counts_per_torque: 1000000       # rdt: counts per N m
  timeout_ms: 1000                 # start-up: refuse if a sensor sends no sample within this [ms]
  # With transport: can
  #   left:  {interface: can0, base_id: 0x20}
  #   right: {interface: can1, base_id: 0x20}

cameras:
  # The wrist cameras (V4L2) and their calibrations (OpenCV or ROS camera_info YAML,
  # docs/vision.md). The delivered size must match the calibration. Start-up refuses if a camera
  # cannot be opened or gives no frame within 2 s.
  left:
    device: /dev/video0
    calibration: calibration/left.yaml
    width: 640
    height: 480
    fps: 30
  right:
    device: /dev/video2
    calibration: calibration/right.yaml
    width: 640
    height: 480
    fps: 30

skeleton:
  # The operator's skeleton stream (docs/skeleton-stream.md). No operator at start-up is a
  # warning only: the operator steps in once the object is held at home.
  port: 50300                      # local UDP port the tracker sends to
  bind: 0.0.0.0                    # local address
  source: 192.168.1.20             # the tracker's address (host[:port]); other senders are dropped
  stale_ms: 150                    # frames older than this are dropped [ms]
  timeout_ms: 500                  # no frame for this long: the operator is not tracked [ms]

object:
  # A built-in object (cardboard_box, plastic_tub, large_ball, cooler, plastic_bucket) with its
  # built-in tag layout, or `file:` an object YAML (config/objects/) with `tags:` its layout.
  name: cardboard_box
  # file: objects/my_box.yaml
  # tags: tags/my_box.yaml

grasp:
  # The squeeze, the cell's gravity and the squeeze gain's cap (config/grasp_settings.hpp). All
  # optional; the defaults are every `dualarm sim` mission's.
  squeeze_setpoint_n: 20.0         # eta_s, the squeeze force set-point [N]
  squeeze_gain_m_s_n: 8.0e-4       # K_f, the integral force gain before the stiffness cap [m/(s N)]
  gravity_m_s2: [0, 0, -9.81]      # gravity in the robot's base frame [m/s^2]
  squeeze_loop_gain_1_s: 12.0      # largest squeeze loop gain at the set-point [1/s] (the dead time bounds it)
  auto_squeeze_gain: true          # cap K_f by the object's stiffness curve (when its data sheet has one)

realtime:
  priority: 80                     # SCHED_FIFO priority of the 500 Hz cycle thread [1, 99]
  cpu: -1                          # pin the cycle thread to this CPU (-1: no pinning); see docs/realtime.md
  enforce: true                    # refuse to cycle if a step fails (--no-rt-enforce overrides)
  lock_memory: true                # mlockall: no page faults in the cycle
  wake_budget_p99_us: 100          # wake-latency budget (docs/realtime.md, "The budget"): dualarm doctor
  wake_budget_max_us: 500          #   --config judges its jitter run by it; dualarm run reports against it

log:
  csv: /var/log/dualarm/telemetry.csv   # the cycle's telemetry (empty or absent: none); --log overrides
  flush_on_fault: true                  # flush the log at once on a loop break

supervisor:
  locate_timeout_s: 12.0           # locate -> stopped (object_not_found) after this [s]
  approach_timeout_s: 25.0         # approach -> safe hold (grasp_failed) after this [s]
  motion_timeout_s: 30.0           # lift, home, release -> safe hold (target_not_reached) [s]
  ease_fraction: 0.5               # "ease squeeze" reaction: fraction of the set-point (0, 1]

teleop:
  # The tracker's orientation in the robot base frame: R_BK as three rows, or rpy_BK_deg
  # [roll, pitch, yaw] (Z-Y-X, degrees), not both. This default: the tracker at the robot
  # looking along x_B at the operator, y_K up.
  R_BK:
    - [0, 0, 1]
    - [1, 0, 0]
    - [0, 1, 0]
  scale: 1.0                       # object translation per hand translation
  max_speed_m_s: 0.10              # command rate limits
  max_rate_rad_s: 0.5
  max_rotation_rad: 0.7            # largest rotation from the clutch orientation
  box_min_m: [-0.15, -0.15, -0.10] # the object stays in this box around its clutch position [m]
  box_max_m: [0.15, 0.15, 0.15]
  width_gate_m: 0.2                # posture gate on the hand-to-hand distance [m]
