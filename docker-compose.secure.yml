# The secured set-up: every container logs in, and only schema and planner may command the robot.
#   imitate security init deploy/security     # once: passwords, users.txt, zenohd.json5
#   docker compose -f docker-compose.yml -f docker-compose.secure.yml up --build
# Each service reads its password from a compose secret (IMITATE_CREDENTIALS); the router reads
# the dictionary and the access rules from deploy/security. zenohd's REST plugin is off here: it
# would act with the router's own session, which no rule covers. Clients outside compose log in
# with `imitate query KEY --credentials deploy/security/operator.credentials`.
services:
  router:
    command: ["--config", "/etc/zenoh/security/zenohd.json5"]
    volumes:
      - ./deploy/security:/etc/zenoh/security:ro
    # tls/ for other machines (`imitate security init deploy/security --tls-host HOST`); the
    # containers use tcp/router:7447 on compose's own network. The base file also publishes
    # 7447 on the host: firewall it, or drop that line, where other machines can reach it.
    ports:
      - "7448:7448"

  robot:
    environment:
      IMITATE_CREDENTIALS: /run/secrets/robot
    secrets: [robot]

  schema:
    environment:
      IMITATE_CREDENTIALS: /run/secrets/schema
    secrets: [schema]

  library:
    environment:
      IMITATE_CREDENTIALS: /run/secrets/library
    secrets: [library]

  planner:
    environment:
      IMITATE_CREDENTIALS: /run/secrets/planner
    secrets: [planner]

  vision:
    environment:
      IMITATE_CREDENTIALS: /run/secrets/vision
    secrets: [vision]

secrets:
  robot:
    file: ./deploy/security/robot.credentials
  schema:
    file: ./deploy/security/schema.credentials
  library:
    file: ./deploy/security/library.credentials
  planner:
    file: ./deploy/security/planner.credentials
  vision:
    file: ./deploy/security/vision.credentials
