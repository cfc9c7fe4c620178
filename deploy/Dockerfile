# The quadnav binary in a small image, for deploy/kubernetes/.
#   docker build -f deploy/Dockerfile -t quadnav .
FROM rust:1.89-slim AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin quadnav

FROM debian:bookworm-slim
COPY --from=build /src/target/release/quadnav /usr/local/bin/quadnav
ENTRYPOINT ["quadnav"]
