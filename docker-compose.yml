# Hearth: routers and services, one image, one command each.
#
#   python deploy/new_home.py --home flat1 --cloud-host cloud-router --hub-host hub-router
#   HEARTH_HOME=flat1 docker compose --profile cloud up -d     # on the cloud host
#   HEARTH_HOME=flat1 docker compose --profile hub up -d       # on the home hub
#   HEARTH_INFERENCE=cloud ... --profile hub up -d              # the hub asks the cloud predictor each tick
#   ... --profile hub --profile sim up -d                       # the hub with a simulated home
#
# Secrets (certificates, passwords, router configs with access control) come from
# deploy/new_home.py into deploy/secrets/, mounted read-only; nothing secret is in the image.
# On separate machines, give --cloud-host the cloud's public name and publish port 7448 there.
# tests/deploy/test_compose.py checks every command and file here, and runs the commands outside Docker.

x-hearth: &hearth
  image: hearth:0.1.0
  build: { context: ., dockerfile: deploy/Dockerfile }
  restart: unless-stopped
  environment:
    HEARTH_HOME: ${HEARTH_HOME:-flat1}
  volumes:
    - ./deploy/secrets:/app/deploy/secrets:ro
    # the household definitions (HOMER+ format): services default to ../shared/homer_plus/householdA
    - ${HEARTH_DATA:-../shared/homer_plus}:/shared/homer_plus:ro
    - hearth-state:/var/lib/hearth

services:
  # ---- the home hub ----
  hub-router:
    <<: *hearth
    profiles: [hub]
    command: [hearth, router, --config, "deploy/secrets/${HEARTH_HOME:-flat1}/hub.json5"]
    ports: ["7447:7447"]

  activity:
    <<: *hearth
    profiles: [hub]
    depends_on: [hub-router]
    command: [hearth, run, activity, --config, deploy/profiles/hub/activity.yaml,
              --zenoh-config, "deploy/secrets/${HEARTH_HOME:-flat1}/clients/activity.json5"]

  predictor:
    <<: *hearth
    profiles: [hub]
    depends_on: [hub-router]
    environment:
      HEARTH_HOME: ${HEARTH_HOME:-flat1}
      # HEARTH_INFERENCE=cloud: ask the cloud predictor each tick, predict here when it does not answer
      HEARTH_PREDICTOR_INFERENCE: ${HEARTH_INFERENCE:-local}
    command: [hearth, run, predictor, --config, deploy/profiles/hub/predictor.yaml,
              --zenoh-config, "deploy/secrets/${HEARTH_HOME:-flat1}/clients/predictor.json5"]

  executor:
    <<: *hearth
    profiles: [hub]
    depends_on: [hub-router]
    command: [hearth, run, executor, --config, deploy/profiles/hub/executor.yaml,
              --zenoh-config, "deploy/secrets/${HEARTH_HOME:-flat1}/clients/executor.json5"]

  recorder:
    <<: *hearth
    profiles: [hub]
    depends_on: [hub-router]
    stop_grace_period: 30s   # SIGTERM: writes what is queued and closes the MCAP file
    command: [hearth, run, recorder, --config, deploy/profiles/hub/recorder.yaml,
              --zenoh-config, "deploy/secrets/${HEARTH_HOME:-flat1}/clients/recorder.json5"]

  dialogue:
    <<: *hearth
    profiles: [hub]
    depends_on: [hub-router]
    command: [hearth, run, dialogue, --config, deploy/profiles/hub/dialogue.yaml,
              --zenoh-config, "deploy/secrets/${HEARTH_HOME:-flat1}/clients/dialogue.json5"]

  # ---- a simulated home, with the hub profile: docker compose --profile hub --profile sim up ----
  sim:
    <<: *hearth
    profiles: [sim]
    depends_on: [hub-router]
    command: [hearth, run, sim, --config, deploy/profiles/hub/sim.yaml,
              --zenoh-config, "deploy/secrets/${HEARTH_HOME:-flat1}/clients/sim.json5"]

  # ---- the cloud ----
  cloud-router:
    <<: *hearth
    profiles: [cloud]
    command: [hearth, router, --config, deploy/secrets/cloud/cloud.json5]
    ports: ["7448:7448"]

  cloud-predictor:
    <<: *hearth
    profiles: [cloud]
    depends_on: [cloud-router]
    command: [hearth, run, predictor, --config, deploy/profiles/cloud/predictor.yaml,
              --zenoh-config, "deploy/secrets/cloud/clients/${HEARTH_HOME:-flat1}-predictor.json5"]

volumes:
  hearth-state:
