# The image of sarbox-shards.yaml and sarbox-merge.yaml: the sarbox binary (bundled worlds
# compiled in) and the two scripts of this folder. From the repository root:
#   docker build -f examples/cluster/Dockerfile -t sarbox:0.1.0 .
FROM rust:1.89-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p sarbox

FROM debian:bookworm-slim
COPY --from=build /src/target/release/sarbox /usr/local/bin/sarbox
COPY examples/cluster/shard-task.sh examples/cluster/merge-shards.sh /opt/sarbox/
ENTRYPOINT []
