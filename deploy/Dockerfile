# One image for every Hearth process (routers and services); docker-compose.yml gives each its
# command. CPython 3.11: pybullet 3.2.7 ships wheels for 3.10/3.11 only.
FROM python:3.11-slim-bookworm

# openssl: deploy/new_home.py makes certificates with it
RUN apt-get update && apt-get install -y --no-install-recommends openssl \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /app
# torch first (the CPU build, pinned like pyproject.toml): the slow layer changes least
RUN pip install --no-cache-dir torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
COPY pyproject.toml README.md ./
COPY proto proto
COPY hearth hearth
COPY services services
COPY sim_robot sim_robot
COPY deploy deploy
RUN pip install --no-cache-dir -e . \
    && useradd --system --home /var/lib/hearth hearth && mkdir -p /var/lib/hearth \
    && chown hearth /var/lib/hearth
USER hearth
CMD ["hearth", "--help"]
