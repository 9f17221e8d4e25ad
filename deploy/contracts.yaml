# Who may say and hear what on the home hub: deploy/new_home.py turns this into the hub router's
# access_control (default deny) and the cloud router's. Each service entry mirrors the contract
# table of services/<name>/README.md (tests/deploy/test_contracts.py compares them); services with
# no README yet follow their code (dialogue, sim: sim_robot/bridge.py).
#
# <home> is the home id; '*' is one key segment, '**' any number. Every service also publishes
# hearth/<home>/<name>/health and holds the liveliness token hearth/<home>/alive/<name>.
#   publishes: put            subscribes: declare_subscriber (and receiving the puts)
#   serves:    a queryable    requests:   get on a queryable
services:
  activity:
    subscribes: [hearth/<home>/*/raw_activity, hearth/<home>/*/clock]
    publishes: [hearth/<home>/activity/label]
  predictor:
    subscribes: [hearth/<home>/*/scene_graph, hearth/<home>/activity/label]
    publishes: [hearth/<home>/predictor/prediction]
    serves: [hearth/<home>/predictor/predict]
    requests: [hearth/<home>/dialogue/ask,        # the question worth asking (config `questions`)
               hearth/<home>/cloud_predictor/checkpoint,  # the cloud's latest model (`checkpoint_poll_s`)
               hearth/<home>/cloud_predictor/predict]     # the cloud's prediction of a tick (`inference: cloud`)
  executor:
    subscribes: [hearth/<home>/predictor/prediction, hearth/<home>/mapping/scene_graph,
                 hearth/<home>/activity/label, hearth/<home>/*/task_status, hearth/<home>/*/clock]
    publishes: [hearth/<home>/executor/task_$*]   # the only sender of robot tasks
  recorder:
    subscribes: [hearth/<home>/**]
  mapping:                                        # services/mapping/README.md
    subscribes: [hearth/<home>/*/scan, hearth/<home>/*/state, hearth/<home>/*/camera,
                 hearth/<home>/roomcam/*, hearth/<home>/*/clock]
    publishes: [hearth/<home>/mapping/scene_graph, hearth/<home>/mapping/pose]
  # services/dialogue/service.py: asks the resident (the sim's resident, or a person at `hearth ask`)
  dialogue:
    serves: [hearth/<home>/dialogue/ask]
    publishes: [hearth/<home>/dialogue/question, hearth/<home>/dialogue/answer]
    requests: [hearth/<home>/resident/ask, hearth/<home>/terminal/ask]
  terminal:                                       # `hearth ask`: a person answering at a terminal
    serves: [hearth/<home>/terminal/ask]
  # The simulated home (`hearth run sim`, contract in sim_robot/bridge.py): clock, ground truth for
  # scoring, the activity stand-in (recogniser "recogniser"), the robot's sensors and task statuses,
  # the resident answering questions. A real robot gets the robot/* part under its own name.
  sim:
    subscribes: [hearth/<home>/executor/task_$*]
    publishes: [hearth/<home>/sim/*, hearth/<home>/recogniser/raw_activity, hearth/<home>/robot/*,
                hearth/<home>/roomcam/*]
    serves: [hearth/<home>/resident/ask]
  # People and tools on the hub (hearth demo's watcher, dashboards): read everything, say nothing.
  monitor:
    subscribes: [hearth/<home>/**]
    watches: [hearth/<home>/alive/*]

# What crosses the hub-cloud link, as the hub sees the cloud router (certificate CN "cloud"):
# the cloud hears the home's routine (training data) and health; nothing the cloud says reaches a
# home topic, so nothing from the cloud can command the robot. It may only *answer* the hub
# predictor's own queries on two cloud_predictor queryables (a checkpoint, a prediction): a reply
# goes to the one who asked and nowhere else; the hub predictor decides whether to use it.
cloud_link:
  subscribes: [hearth/<home>/activity/label, hearth/<home>/*/scene_graph, hearth/<home>/predictor/prediction,
               hearth/<home>/*/health]
  watches: [hearth/<home>/alive/*]
  serves: [hearth/<home>/cloud_predictor/checkpoint, hearth/<home>/cloud_predictor/predict]
  publishes: []

# Services in the cloud (mutual-TLS client certificates, CN "cloud-<home>-<name>"), as the cloud
# router sees them. Training runs here (the predictor service in observation/refit mode).
cloud_services:
  predictor:                                      # `serve_cloud: true` (services/predictor/README.md)
    subscribes: [hearth/<home>/*/scene_graph, hearth/<home>/activity/label]
    publishes: [hearth/<home>/predictor/prediction]
    serves: [hearth/<home>/predictor/predict, hearth/<home>/cloud_predictor/checkpoint,
             hearth/<home>/cloud_predictor/predict]
  # Dashboards and evaluation in the cloud: hear what the link lets through, say nothing.
  monitor:
    subscribes: [hearth/<home>/activity/label, hearth/<home>/*/scene_graph, hearth/<home>/predictor/prediction,
                 hearth/<home>/*/health]
    watches: [hearth/<home>/alive/*]
