# The simulated fleet in containers: Zenoh's router (with its REST plugin), N Stingers on the
# simulator, a deployment robot, a support robot, and a campaign runner. docs/fleet.md, "The fleet
# in containers"; the images come from deploy/build-images (no registry needed).
#
#   deploy/build-images
#   docker-compose -f deploy/compose.yml up -d               # router, 2 Stingers, d1, u1, recorder
#   docker-compose -f deploy/compose.yml run --rm campaign   # the sample campaign; exit = outcome
#   docker-compose -f deploy/compose.yml down
#
# Compose file format 2.4: health-gated start-up (depends_on conditions) and `scale` work with
# the docker-compose 1.x of Debian as with the `docker compose` plugin.
version: "2.4"

x-robot: &robot
  image: ${STINGER_IMAGE:-stinger:local}
  init: true
  restart: on-failure
  networks: [fleet]
  environment:
    RUST_LOG: ${RUST_LOG:-warn}
  depends_on:
    router:
      condition: service_healthy

services:
  router:
    image: ${STINGER_IMAGE:-stinger:local}
    init: true
    restart: on-failure
    networks: [fleet]
    command: ["stinger-router", "--zenoh-config", "/etc/stinger/router.json5", "--rest-http-port", "8000"]
    environment:
      RUST_LOG: ${RUST_LOG:-warn}
    ports:
      # The host's loopback only: the REST plugin has no authentication (docs/security.md).
      - "127.0.0.1:${STINGER_REST_PORT:-8000}:8000"
      - "127.0.0.1:${STINGER_ZENOH_PORT:-7447}:7447"
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "router", "--quiet",
             "--mode", "client", "--connect", "tcp/127.0.0.1:7447", "--no-scouting", "--timeout-s", "2"]
      interval: 2s
      timeout: 5s
      retries: 30

  stinger:
    <<: *robot
    scale: ${STINGER_COUNT:-2}
    # Replica k is Stinger `s{k}` (seed k): the same robots as `stingerctl fleet` starts.
    command: ["stinger-agent", "--id-from-container", "s", "--holder", "remote", "--scenario", "rectangle",
              "--zenoh-config", "/etc/stinger/robot.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "stinger", "--id-from-container", "s", "--quiet",
             "--zenoh-config", "/etc/stinger/robot.json5", "--timeout-s", "2"]
      interval: 3s
      timeout: 5s
      retries: 30

  deployer:
    <<: *robot
    command: ["deployment-robot", "--id", "d1", "--mine", "/fleet/mines/koutzi-sample.toml",
              "--zenoh-config", "/etc/stinger/robot.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "deployer", "--id", "d1", "--quiet",
             "--zenoh-config", "/etc/stinger/robot.json5", "--timeout-s", "2"]
      interval: 2s
      timeout: 5s
      retries: 30

  support:
    <<: *robot
    command: ["support-robot", "--id", "u1", "--mine", "/fleet/mines/koutzi-sample.toml",
              "--zenoh-config", "/etc/stinger/robot.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "support", "--id", "u1", "--quiet",
             "--zenoh-config", "/etc/stinger/robot.json5", "--timeout-s", "2"]
      interval: 2s
      timeout: 5s
      retries: 30

  # Records the whole fleet (every robot's status, telemetry, events and the scene) into the
  # named volume `recordings` (docs/recording.md): /recordings/fleet.mcap, rewritten at each
  # start. SIGINT on `stop`/`down`, so the file gets its summary. Copy it out with
  #   docker cp "$(docker-compose -f deploy/compose.yml ps -q recorder)":/recordings/fleet.mcap out/
  recorder:
    <<: *robot
    command: ["stingerctl", "record", "--out", "/recordings/fleet.mcap",
              "--zenoh-config", "/etc/stinger/robot.json5"]
    stop_signal: SIGINT
    volumes:
      - recordings:/recordings

  # Runs a campaign file once and exits with its outcome (0 every site drilled or skipped with a
  # reason, 1 a site failed, 2 could not run). Not started by `up`: `run --rm campaign`.
  campaign:
    image: ${STINGER_IMAGE:-stinger:local}
    init: true
    restart: "no"
    networks: [fleet]
    profiles: [campaign]
    command: ["stingerctl", "campaign", "--file", "${STINGER_CAMPAIGN:-/fleet/campaigns/koutzi-sample.toml}",
              "--zenoh-config", "/etc/stinger/robot.json5", "--json"]
    environment:
      RUST_LOG: ${RUST_LOG:-warn}
    depends_on:
      stinger:
        condition: service_healthy
      deployer:
        condition: service_healthy
      support:
        condition: service_healthy

networks:
  fleet: {}

volumes:
  recordings: {}
