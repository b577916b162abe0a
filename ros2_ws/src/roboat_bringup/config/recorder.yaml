# The recorder node (roboat_bringup/recorder_node.py). The orchestrator sets output_dir and topics
# for each run; these are the defaults it starts from.
/**:
  ros__parameters:
    output_dir: ""            # [path] bag directory to create; required (the orchestrator sets <run>/bag)
    record_all: true          # [bool] also record every other topic that appears (like ros2 bag record -a)
    exclude: ["/parameter_events"]  # [topic names, or prefixes ending in /] never recorded; parameters are in the run manifest
    discovery_period_s: 0.5   # [s] how often to look for new topics
    flush_period_s: 1.0       # [s] chunks reach the disk at least this often (bounds what a crash can lose)
    queue_depth: 1000         # [messages] keep_last depth of every recording subscription
