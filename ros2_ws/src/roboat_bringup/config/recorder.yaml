# Parameters of the recorder node (roboat_bringup.recorder_node.RecorderNode), every key at its
# default.
#
# Generated from roboat_bringup.recorder_config.PARAM_SPECS by `python -m roboat_bringup.docgen`: do
# not edit by hand. Change the spec and re-run the command (tests/unit/test_node_yaml.py fails when
# this file is stale).
#
# Tags:
#   [TEAM]      a fact of the whole team: the orchestrator's team plan sets it for every node; a
#               node started by hand must be given the team's value.
#   [DERIVED]   the orchestrator derives it for each run; started by hand, set it yourself.
#   [ADVANCED]  a tuning or research key: leave it unless you know why to change it.
/**:
  ros__parameters:
    # [DERIVED] bag directory to create (rosbag2 layout: metadata.yaml + <dir>_0.mcap)
    output_dir: ""

    # [DERIVED] topics to subscribe before they appear, as 'name|pkg/msg/Type'
    # Left out: a parameter file cannot give an empty string array (rcl cannot type it); the node's
    # default is empty.
    # topics: []

    # [TEAM] the team's control rate: in simulated time a header stamp up to one period ahead of the
    # bag's clock when the message was sent is its publish time
    # [Hz] Range [0.1, 1000].
    control_rate_hz: 10.0

    # also record every other topic that appears (like ros2 bag record -a)
    record_all: true

    # topic names (exact) or prefixes ending in '/' never recorded (parameters are in the run
    # manifest)
    exclude: [/parameter_events]

    # [ADVANCED] how often to look for new topics
    # [s] Range [0.05, 10].
    discovery_period_s: 0.5

    # [ADVANCED] chunks reach the disk at least this often (bounds loss on a crash)
    # [s] Range [0.05, 60].
    flush_period_s: 1.0

    # [ADVANCED] subscription queue depth (keep_last)
    # [messages] Range [10, 100000].
    queue_depth: 1000
