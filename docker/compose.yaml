# The daemon on the embedded default scene plus the stand-in bridge simulator feeding it.
#   ECHOTWIN_CONTROL_TOKEN=$(head -c 18 /dev/urandom | base64) docker compose -f docker/compose.yaml up --build
#   nc 127.0.0.1 10110        (DPT/DBT once per second)
#   http://127.0.0.1:8080/    (the console; control with the token, viewing without)
# The ports are published on the host's loopback; for other hosts, drop the "127.0.0.1:".
services:
  echotwind:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: echotwin:latest
    environment:
      # Unset or empty: no remote control (the console is view-only).
      ECHOTWIN_CONTROL_TOKEN: ${ECHOTWIN_CONTROL_TOKEN:-}
    ports:
      - "127.0.0.1:10110:10110/udp"   # NMEA in, from a bridge simulator on the host
      - "127.0.0.1:10110:10110/tcp"   # NMEA out
      - "127.0.0.1:10111:10111/tcp"   # echogram (Ping protocol)
      - "127.0.0.1:8080:8080/tcp"     # console, API, /metrics
    restart: unless-stopped

  feed:
    image: echotwin:latest
    depends_on:
      - echotwind
    entrypoint: ["echotwin"]
    command: ["feed", "--to", "udp://echotwind:10110", "--rate-hz", "2"]
    restart: unless-stopped

  # --- An exercise on the DDS bus (issue 9): `docker compose -f docker/compose.yaml --profile exercise up`
  # Two own-ships, one daemon each (OWN1, OWN2), each fed by its own stand-in bridge simulator over
  # NMEA, and a console that prints the whole exercise from the bus. All share DDS domain 0,
  # partition "exercise-1". The services above are unchanged and start without the profile.
  ship1:
    image: echotwin:latest
    profiles: ["exercise"]
    environment:
      CYCLONEDDS_URI: file:///etc/echotwin/cyclonedds.xml
      ECHOTWIN_CONTROL_TOKEN: ${ECHOTWIN_CONTROL_TOKEN:-}
    volumes:
      - ./cyclonedds-compose.xml:/etc/echotwin/cyclonedds.xml:ro
    command: ["--nmea-in", "udp://0.0.0.0:10110", "--nmea-out", "tcp://0.0.0.0:10110", "--http", "0.0.0.0:8080",
              "--echogram-out", "tcp://0.0.0.0:10111", "--config", "/etc/echotwin/ship.json",
              "--bus-domain", "0", "--bus-partition", "exercise-1"]
    configs:
      - source: own1
        target: /etc/echotwin/ship.json
    ports:
      - "127.0.0.1:8081:8080/tcp"
      - "127.0.0.1:10121:10110/tcp"
      - "127.0.0.1:10131:10111/tcp"
    restart: unless-stopped

  ship2:
    image: echotwin:latest
    profiles: ["exercise"]
    environment:
      CYCLONEDDS_URI: file:///etc/echotwin/cyclonedds.xml
      ECHOTWIN_CONTROL_TOKEN: ${ECHOTWIN_CONTROL_TOKEN:-}
    volumes:
      - ./cyclonedds-compose.xml:/etc/echotwin/cyclonedds.xml:ro
    command: ["--nmea-in", "udp://0.0.0.0:10110", "--nmea-out", "tcp://0.0.0.0:10110", "--http", "0.0.0.0:8080",
              "--echogram-out", "tcp://0.0.0.0:10111", "--config", "/etc/echotwin/ship.json",
              "--bus-domain", "0", "--bus-partition", "exercise-1"]
    configs:
      - source: own2
        target: /etc/echotwin/ship.json
    ports:
      - "127.0.0.1:8082:8080/tcp"
      - "127.0.0.1:10122:10110/tcp"
      - "127.0.0.1:10132:10111/tcp"
    restart: unless-stopped

  feed1:
    image: echotwin:latest
    profiles: ["exercise"]
    depends_on: [ship1]
    entrypoint: ["echotwin"]
    command: ["feed", "--to", "udp://ship1:10110", "--rate-hz", "2"]
    restart: unless-stopped

  feed2:
    image: echotwin:latest
    profiles: ["exercise"]
    depends_on: [ship2]
    entrypoint: ["echotwin"]
    command: ["feed", "--to", "udp://ship2:10110", "--rate-hz", "2", "--start-m", "1500"]
    restart: unless-stopped

  # The exercise console: every sounding and alarm of every ship, as JSON lines (docker compose logs -f console).
  console:
    image: echotwin:latest
    profiles: ["exercise"]
    depends_on: [ship1, ship2]
    environment:
      CYCLONEDDS_URI: file:///etc/echotwin/cyclonedds.xml
    volumes:
      - ./cyclonedds-compose.xml:/etc/echotwin/cyclonedds.xml:ro
    entrypoint: ["echotwin"]
    command: ["bus", "tap", "--domain", "0", "--partition", "exercise-1", "--topic", "sounding", "--topic", "alarm",
              "--topic", "command_result"]
    restart: unless-stopped

configs:
  own1:
    content: |
      {"schema": "echotwin.daemon/1", "ships": [{"id": "OWN1"}]}
  own2:
    content: |
      {"schema": "echotwin.daemon/1", "ships": [{"id": "OWN2"}]}
