# syntax=docker/dockerfile:1
# Pourlab in three stages: the viewer built with Node, the server built with Rust in release
# mode, and a slim run stage with only the binary, the viewer's files and a non-root user.
# Build from the repository root: docker build -f docker/Dockerfile -t pourlab .

FROM node:20-bookworm-slim AS web
WORKDIR /src/web-client
COPY web-client/package.json web-client/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY web-client/ ./
RUN npx vite build

FROM rust:1.95-slim-bookworm AS server
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY server/ server/
COPY tests/ tests/
RUN cargo build --release --locked -p pourlab --bin pourlab

FROM debian:bookworm-slim
# The serial tracker is reached through the dialout group, which owns /dev/ttyUSB* and /dev/ttyS*.
RUN groupadd --system --gid 10001 pourlab \
    && useradd --system --uid 10001 --gid 10001 --groups dialout --home-dir /data --shell /usr/sbin/nologin pourlab \
    && mkdir -p /data \
    && chown 10001:10001 /data
COPY --from=server /src/target/release/pourlab /usr/local/bin/pourlab
COPY --from=web /src/web-client/dist /usr/share/pourlab/web
# Inside a container the server must listen beyond loopback to be reachable through the
# published port; the compose file publishes it on the host's loopback only by default.
ENV POURLAB_BIND=0.0.0.0:8080 \
    POURLAB_WEB=/usr/share/pourlab/web \
    POURLAB_DATA=/data
USER 10001:10001
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8080
# `pourlab health` GETs /healthz on the bound port: the slim image needs no curl for it.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 CMD ["pourlab", "health"]
# Exec form, so SIGTERM from `docker stop` reaches the server, which stops cleanly.
ENTRYPOINT ["pourlab"]
CMD ["serve"]
