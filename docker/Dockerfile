# ROSCo-LCM: every process of the system in one image.
# Build from the repository root:  docker build -f docker/Dockerfile -t rosco-lcm .
# Run the default set:             docker run --rm --init --network host rosco-lcm
# Host networking is required: LCM multicast does not cross Docker bridge networks.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# Graphviz's dot draws `rosco graph` pictures.
RUN apt-get update && apt-get install -y --no-install-recommends graphviz && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/rosco
COPY . .
RUN pip install .

CMD ["rosco", "launch", "default"]
