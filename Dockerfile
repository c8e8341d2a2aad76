# The graspdb binary in a small Debian image, for the Kubernetes indexed Job in deploy/k8s/
# (and any scheduler that runs containers).
#   docker build -t graspdb .
#   docker run --rm -v /data:/data graspdb build --store /data/stores/shard-0 \
#       --objects /data/meshes --hand /data/hands/sah.toml --shard 0/4
FROM rust:1-bookworm AS build
# qhull's build runs bindgen: libclang.
RUN apt-get update && apt-get install -y --no-install-recommends libclang-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p graspdb && cp target/release/graspdb /usr/local/bin/graspdb

FROM debian:bookworm-slim
COPY --from=build /usr/local/bin/graspdb /usr/local/bin/graspdb
# The built-in hand files, so `--hand /opt/graspdb/hands/sah.toml` works without a volume.
COPY data/hands /opt/graspdb/hands
ENTRYPOINT ["graspdb"]
