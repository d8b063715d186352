# Secure mode for the compose fleet (docs/security.md), laid over deploy/compose.yml:
#
#   deploy/build-images
#   export STINGER_COUNT=2      # the Stingers certificates are made for (not --scale)
#   docker-compose -f deploy/compose.yml -f deploy/compose.secure.yml up -d
#   docker-compose -f deploy/compose.yml -f deploy/compose.secure.yml run --rm campaign
#   docker-compose -f deploy/compose.yml -f deploy/compose.secure.yml down -v   # -v: the certificates too
#
# A one-shot `certs` service runs `stingerctl certs` into the volume `certs` (mounted at /certs
# everywhere) before the router starts: a fleet CA, and a certificate, password and Zenoh
# configuration for the router (router-hub), every Stinger (stinger-s1 ... stinger-sN), d1, u1,
# the campaign runner (mission-campaign) and the health checks (observer-health). Started
# again, it keeps them (`--reuse`); asked for other Stingers, it refuses until `down -v`. The
# CA's key is not kept: no container can sign a new subject.
#
# Every link is QUIC (TLS 1.3) with client certificates and a password; the router listens on QUIC only
# and enforces the fleet's access-control policy. Its REST plugin is off: it would answer
# anyone with the router's own rights (docs/security.md, "The router's REST plugin").
version: "2.4"

# Each health check opens a new QUIC session, and a Zenoh 1.10 router admits one handshake at a
# time (eclipse-zenoh/zenoh#2719): a check that gave up mid-handshake (its old 2 s deadline on a
# loaded machine) parked the router's admissions. Checks here wait 8 s, and come every 4 s.
x-health: &health
  interval: 4s
  timeout: 12s
  retries: 30

x-certs: &certs
  volumes:
    - certs:/certs:ro
  depends_on:
    certs:
      condition: service_completed_successfully

services:
  certs:
    image: ${STINGER_IMAGE:-stinger:local}
    restart: "no"
    command: ["stingerctl", "certs", "--out", "/certs", "--reuse", "--discard-ca-key",
              "--router", "hub", "--stinger-count", "${STINGER_COUNT:-2}",
              "--deployer", "d1", "--support", "u1",
              "--mission", "campaign", "--observer", "health",
              "--listen", "quic/0.0.0.0:7447", "--connect", "quic/router:7447", "--san", "router"]
    volumes:
      - certs:/certs

  router:
    <<: *certs
    command: ["stinger-router", "--zenoh-config", "/certs/router-hub/zenoh.json5", "--rest-http-port", "none"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "router", "--quiet",
             "--zenoh-config", "/certs/observer-health/zenoh.json5", "--timeout-s", "8"]
      <<: *health

  stinger:
    <<: *certs
    command: ["stinger-agent", "--id-from-container", "s", "--holder", "remote", "--scenario", "rectangle",
              "--zenoh-config", "/certs/stinger-{id}/zenoh.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "stinger", "--id-from-container", "s", "--quiet",
             "--zenoh-config", "/certs/observer-health/zenoh.json5", "--timeout-s", "8"]
      <<: *health

  deployer:
    <<: *certs
    command: ["deployment-robot", "--id", "d1", "--mine", "/fleet/mines/koutzi-sample.toml",
              "--zenoh-config", "/certs/deployer-d1/zenoh.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "deployer", "--id", "d1", "--quiet",
             "--zenoh-config", "/certs/observer-health/zenoh.json5", "--timeout-s", "8"]
      <<: *health

  support:
    <<: *certs
    command: ["support-robot", "--id", "u1", "--mine", "/fleet/mines/koutzi-sample.toml",
              "--zenoh-config", "/certs/support-u1/zenoh.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "support", "--id", "u1", "--quiet",
             "--zenoh-config", "/certs/observer-health/zenoh.json5", "--timeout-s", "8"]
      <<: *health

  # The recorder as an observer (it only subscribes; docs/recording.md). Untested in secure mode.
  recorder:
    <<: *certs
    command: ["stingerctl", "record", "--out", "/recordings/fleet.mcap",
              "--zenoh-config", "/certs/observer-health/zenoh.json5"]

  campaign:
    volumes:
      - certs:/certs:ro
    command: ["stingerctl", "campaign", "--file", "${STINGER_CAMPAIGN:-/fleet/campaigns/koutzi-sample.toml}",
              "--zenoh-config", "/certs/mission-campaign/zenoh.json5", "--json"]

volumes:
  certs: {}
