# The distributed set-up: a zenohd router, one container per service, a Rerun web viewer.
# docker compose up --build, then: curl http://localhost:8000/health/** (zenohd REST),
# http://localhost:9090 (Rerun web viewer: open it in a browser), or
# `imitate query schema/info -e tcp/localhost:7447` (any Zenoh client: README "Docker compose").
# The robot runs the embedded simulator; for the real robot see README "Two machines".
x-service: &service
  build: .
  image: imitate:latest
  restart: unless-stopped
  depends_on: [router]
  environment:
    IMITATE_RECORDING_ID: imitate-compose
    # One robot's stack among several on a router: IMITATE_NAMESPACE=lab/pioneer1 docker compose
    # up (README "Several robots on one network"); unset, the keys are the contract's own.
    IMITATE_NAMESPACE: ${IMITATE_NAMESPACE:-}

services:
  router:
    image: eclipse/zenoh:1.10.2
    command: ["--config", "/etc/zenoh/zenohd.json5"]
    volumes:
      - ./deploy/zenohd.json5:/etc/zenoh/zenohd.json5:ro
    ports:
      - "7447:7447"
      - "8000:8000"

  viewer:
    <<: *service
    depends_on: []
    entrypoint: ["rerun"]
    command: ["--serve-web", "--web-viewer-port", "9090", "--port", "9876", "--bind", "0.0.0.0"]
    ports:
      - "9090:9090"
      - "9876:9876"

  robot:
    <<: *service
    # Simulator by default. On the robot's laptop, replace `sim` with the serial device and add
    #   devices: ["/dev/ttyUSB0:/dev/ttyUSB0"]
    command: ["serve", "robot", "--connect", "tcp/router:7447", "--robot", "sim",
              "--rerun", "connect:rerun+http://viewer:9876/proxy"]

  schema:
    <<: *service
    command: ["serve", "schema", "--connect", "tcp/router:7447",
              "--rerun", "connect:rerun+http://viewer:9876/proxy"]

  library:
    <<: *service
    command: ["serve", "library", "--connect", "tcp/router:7447", "--data-dir", "/data",
              "--rerun", "connect:rerun+http://viewer:9876/proxy"]
    volumes:
      - library-data:/data

  planner:
    <<: *service
    command: ["serve", "planner", "--connect", "tcp/router:7447", "--data-dir", "/data",
              "--rerun", "connect:rerun+http://viewer:9876/proxy"]
    volumes:
      - planner-data:/data

  vision:
    <<: *service
    # A rendered demonstration by default; a camera needs devices: ["/dev/video0:/dev/video0"]
    # and `--source 0`.
    command: ["serve", "vision", "--connect", "tcp/router:7447",
              "--rerun", "connect:rerun+http://viewer:9876/proxy"]

volumes:
  library-data:
  planner-data:
