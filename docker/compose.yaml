# The daemon on the embedded default scene plus the stand-in bridge simulator feeding it.
#   docker compose -f docker/compose.yaml up --build
#   nc 127.0.0.1 10110        (DPT/DBT once per second)
services:
  echotwind:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: echotwin:latest
    ports:
      - "127.0.0.1:10110:10110/tcp"
      - "127.0.0.1:8080:8080/tcp"
    restart: unless-stopped

  feed:
    image: echotwin:latest
    depends_on:
      - echotwind
    entrypoint: ["echotwin"]
    command: ["feed", "--to", "udp://echotwind:10110", "--rate-hz", "2"]
    restart: unless-stopped
