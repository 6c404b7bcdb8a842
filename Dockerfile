# Rotation Service container image.
#
# BASE defaults to the official slim Python image. Any Debian-like image that has
# `python3 -m venv` works too (the smoke test builds one with debootstrap):
#   docker build --build-arg BASE=local/debian:bookworm -t rotation-service .
ARG BASE=python:3.12-slim

# ---- build stage: a virtual environment with the dependencies, then the package
FROM ${BASE} AS build

ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONDONTWRITEBYTECODE=1

RUN python3 -m venv /opt/venv

# A C compiler for the core's fused kernels (core/_kernels.c, plain C with no Python headers), in this stage
# only: the runtime image gets the built library and no compiler. Debian's own, at the base's version.
# hadolint ignore=DL3008
RUN if ! command -v cc >/dev/null 2>&1; then \
        apt-get update \
        && apt-get install -y --no-install-recommends gcc libc6-dev \
        && rm -rf /var/lib/apt/lists/*; \
    fi

WORKDIR /src

# Dependencies get their own layer, keyed on pyproject.toml alone, so that a
# change to the source does not reinstall them. NumPy's own test suite (17 MB)
# is not needed at run time.
COPY pyproject.toml ./
RUN python3 -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" > /tmp/requirements.txt \
    && /opt/venv/bin/pip install --no-cache-dir -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt \
    && find /opt/venv -type d -path '*/site-packages/numpy/*' -name tests -prune -exec rm -rf {} +

# The package itself, without dependencies (they are all in the layer above).
COPY pyproject.toml README.md ./
COPY core/ ./core/
COPY service/ ./service/
RUN /opt/venv/bin/pip install --no-cache-dir --no-deps /src \
    && /opt/venv/bin/pip uninstall --yes setuptools pip

# ---- runtime stage: the base image plus the virtual environment, nothing else
FROM ${BASE} AS runtime

COPY --from=build /opt/venv /opt/venv

ENV PATH=/opt/venv/bin:${PATH} \
    HOME=/tmp \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    ROTATION_SERVICE_HOST=0.0.0.0 \
    ROTATION_SERVICE_PORT=8000

# A numeric user, so that Kubernetes can check runAsNonRoot without /etc/passwd.
USER 10001:10001
WORKDIR /opt/venv
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/healthz' % os.environ.get('ROTATION_SERVICE_PORT', '8000'), timeout=4)"]

STOPSIGNAL SIGTERM
CMD ["python", "-m", "service"]
