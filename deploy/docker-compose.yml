# qpriod in a container with its database on a named volume.
#   export QPRIO_TOKEN=$(openssl rand -hex 32)
#   docker compose -f deploy/docker-compose.yml up -d --build
# CI jobs then use QPRIO_SERVER=http://<this host>:8080 and the same QPRIO_TOKEN.
services:
  qpriod:
    build:
      context: ..
      dockerfile: Dockerfile
    image: qprio:latest
    restart: unless-stopped
    environment:
      # Required: the image listens on 0.0.0.0 and qpriod refuses to start there without a token.
      QPRIO_TOKEN: ${QPRIO_TOKEN:?set QPRIO_TOKEN to the API token}
    ports:
      - "8080:8080"
    volumes:
      - qprio-data:/var/lib/qprio
    stop_grace_period: 30s

volumes:
  qprio-data:
