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


# --- Profile `postgres`: PostgreSQL and two qpriod replicas behind nginx, on port 8081 ------------
#   export QPRIO_TOKEN=$(openssl rand -hex 32) QPRIO_PG_PASSWORD=$(openssl rand -hex 16)
#   docker compose -f deploy/docker-compose.yml --profile postgres up -d --build postgres qpriod-a qpriod-b proxy
# Both replicas share one database (each with its own model cache); nginx spreads requests over them
# and takes a replica out while its /readyz fails. See docs/deploy.md (when to choose PostgreSQL,
# backups, failover, moving an existing SQLite database over with `qpriod copy`).
  postgres:
    profiles: [postgres]
    image: postgres:15
    restart: unless-stopped
    environment:
      POSTGRES_DB: qprio
      POSTGRES_USER: qprio
      POSTGRES_PASSWORD: ${QPRIO_PG_PASSWORD:?set QPRIO_PG_PASSWORD to the database password}
    volumes:
      - qprio-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "qprio", "-d", "qprio"]
      interval: 5s
      timeout: 5s
      retries: 12

  qpriod-a: &replica
    profiles: [postgres]
    image: qprio:latest
    build:
      context: ..
      dockerfile: Dockerfile
    restart: unless-stopped
    depends_on:
      postgres:
        condition: service_healthy
    environment:
      QPRIO_TOKEN: ${QPRIO_TOKEN:?set QPRIO_TOKEN to the API token}
      QPRIO_DB: postgresql://qprio@postgres:5432/qprio?sslmode=disable
      # libpq reads the password from the environment, so it never appears in --db or the logs.
      PGPASSWORD: ${QPRIO_PG_PASSWORD:?set QPRIO_PG_PASSWORD to the database password}
    stop_grace_period: 30s

  qpriod-b: *replica

  proxy:
    profiles: [postgres]
    image: nginx:1.25
    restart: unless-stopped
    depends_on: [qpriod-a, qpriod-b]
    ports:
      - "8081:8080"
    volumes:
      - ./nginx-replicas.conf:/etc/nginx/conf.d/default.conf:ro

volumes:
  qprio-data:
  qprio-pg:
