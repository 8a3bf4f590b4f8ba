# Pourlab with an optional ISOTRAK II tracker. From the repository root:
#   docker compose -f docker/compose.yaml up --build
# Settings come from the environment (or a .env file beside this one); see the README's
# "Deployment" section.
services:
  pourlab:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: pourlab:latest
    restart: unless-stopped
    environment:
      # The control token; leave empty for a random one (printed in the log).
      POURLAB_TOKEN: ${POURLAB_TOKEN:-}
      POURLAB_SCENE: ${POURLAB_SCENE:-thesis}
      POURLAB_RATE: ${POURLAB_RATE:-1000}
      POURLAB_STREAM_RATE: ${POURLAB_STREAM_RATE:-60}
      # The tracker's serial device inside the container; empty runs without a tracker.
      POURLAB_TRACKER: ${POURLAB_TRACKER:-}
      POURLAB_TRACKER_BAUD: ${POURLAB_TRACKER_BAUD:-115200}
      # ascii or binary records; station to container bindings such as 1=cup (default: station
      # 1 drives the scene's first movable container).
      POURLAB_TRACKER_FORMAT: ${POURLAB_TRACKER_FORMAT:-ascii}
      POURLAB_TRACKER_STATION: ${POURLAB_TRACKER_STATION:-}
      # A file under /data to record every input to, for `pourlab replay`; empty: none. On a
      # restart an existing file is renamed aside (FILE.<unix-seconds>), not overwritten.
      POURLAB_RECORD: ${POURLAB_RECORD:-}
      RUST_LOG: ${RUST_LOG:-info}
    ports:
      # Loopback only unless POURLAB_PUBLISH says otherwise (e.g. 0.0.0.0:8080 for a classroom).
      - "${POURLAB_PUBLISH:-127.0.0.1:8080}:8080"
    volumes:
      # Scenes, recordings and the saved tracker calibration.
      - ${POURLAB_DATA_DIR:-./data}:/data
    # To attach the tracker, uncomment and name the host's device (a USB adapter is usually
    # /dev/ttyUSB0), and set POURLAB_TRACKER=/dev/ttyUSB0.
    # devices:
    #   - /dev/ttyUSB0:/dev/ttyUSB0
    stop_signal: SIGTERM
    stop_grace_period: 10s
