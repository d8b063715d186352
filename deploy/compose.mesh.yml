# A mesh of routers for the compose fleet (docs/fleet.md, "A mesh of routers"), laid over
# deploy/compose.yml: one router per gallery of the mine, the robots spread over them, each a
# client of every router it may reach (its own gallery's first), the campaign on any.
#
#   deploy/build-images
#   docker-compose -f deploy/compose.yml -f deploy/compose.mesh.yml up -d
#   docker-compose -f deploy/compose.yml -f deploy/compose.mesh.yml run --rm campaign
#   docker-compose -f deploy/compose.yml -f deploy/compose.mesh.yml down
#
#   gallery 1 (portal)       gallery 2              gallery 3 (face)
#   router  ---------------- router-2 ------------- router-3          backbone (cable-1..3)
#      \_____________________________________________/
#   s1, d1, campaign         u1                     s2               fleet (the radio)
#
# Two networks: `fleet`, the radio every robot and router is on (a robot can reach every router
# on it, as robots between access points can), and `backbone`, the cable between the routers
# only, where router N answers to `cable-N`. Cut a router's cable with
# `docker network disconnect {project}_backbone {project}_router-3_1` (and heal it with
# `docker network connect --alias cable-3 ...`): its robots stay on it, cut off from the rest.
# The configurations are deploy/zenoh/mesh/, mounted at /etc/stinger/mesh: a router's
# (router-N.json5: which routers it links to), a gallery's robots' (gallery-N.json5: the routers
# in the order it tries them), and the Stingers' (stinger-sK.json5, a link to its gallery's:
# s1 and s4 in gallery 1, s2 in gallery 3, s3 in gallery 2; at most four Stingers).
version: "2.4"

x-mesh: &mesh
  volumes:
    - ./zenoh/mesh:/etc/stinger/mesh:ro

x-router: &router
  <<: *mesh
  image: ${STINGER_IMAGE:-stinger:local}
  init: true
  restart: on-failure
  environment:
    RUST_LOG: ${RUST_LOG:-warn}
  healthcheck:
    test: ["CMD", "stingerctl", "health", "--role", "router", "--quiet",
           "--mode", "client", "--connect", "tcp/127.0.0.1:7447", "--no-scouting", "--timeout-s", "2"]
    interval: 2s
    timeout: 5s
    retries: 30

x-after-routers: &after-routers
  router:
    condition: service_healthy
  router-2:
    condition: service_healthy
  router-3:
    condition: service_healthy

services:
  router:
    <<: *mesh
    command: ["stinger-router", "--zenoh-config", "/etc/stinger/mesh/router-1.json5", "--rest-http-port", "8000"]
    networks:
      fleet: {}
      backbone:
        aliases: [cable-1]

  router-2:
    <<: *router
    command: ["stinger-router", "--zenoh-config", "/etc/stinger/mesh/router-2.json5", "--rest-http-port", "none"]
    networks:
      fleet: {}
      backbone:
        aliases: [cable-2]
    depends_on:
      router:
        condition: service_healthy

  router-3:
    <<: *router
    command: ["stinger-router", "--zenoh-config", "/etc/stinger/mesh/router-3.json5", "--rest-http-port", "none"]
    networks:
      fleet: {}
      backbone:
        aliases: [cable-3]
    depends_on:
      router-2:
        condition: service_healthy

  stinger:
    <<: *mesh
    depends_on: *after-routers
    command: ["stinger-agent", "--id-from-container", "s", "--holder", "remote", "--scenario", "rectangle",
              "--zenoh-config", "/etc/stinger/mesh/stinger-{id}.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    # Through gallery 1's list: the check sees the Stinger from across the mesh.
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "stinger", "--id-from-container", "s", "--quiet",
             "--zenoh-config", "/etc/stinger/mesh/gallery-1.json5", "--timeout-s", "2"]

  deployer:
    <<: *mesh
    depends_on: *after-routers
    command: ["deployment-robot", "--id", "d1", "--mine", "/fleet/mines/koutzi-sample.toml",
              "--zenoh-config", "/etc/stinger/mesh/gallery-1.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "deployer", "--id", "d1", "--quiet",
             "--zenoh-config", "/etc/stinger/mesh/gallery-3.json5", "--timeout-s", "2"]

  support:
    <<: *mesh
    depends_on: *after-routers
    command: ["support-robot", "--id", "u1", "--mine", "/fleet/mines/koutzi-sample.toml",
              "--zenoh-config", "/etc/stinger/mesh/gallery-2.json5", "--time-scale", "${STINGER_TIME_SCALE:-50}"]
    healthcheck:
      test: ["CMD", "stingerctl", "health", "--role", "support", "--id", "u1", "--quiet",
             "--zenoh-config", "/etc/stinger/mesh/gallery-3.json5", "--timeout-s", "2"]

  campaign:
    <<: *mesh
    command: ["stingerctl", "campaign", "--file", "${STINGER_CAMPAIGN:-/fleet/campaigns/koutzi-sample.toml}",
              "--zenoh-config", "/etc/stinger/mesh/gallery-1.json5", "--json"]

networks:
  backbone: {}
