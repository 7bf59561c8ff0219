# One image for every rovnav service; docker-compose.yml picks the module per container, and
# on its own (BlueOS, `docker run`) it runs `rovnav up --hardware`.
#
# Two stages: `build` has the compilers (the simulator's navigation-module firmware, built for
# the host, and any dependency without a wheel for this platform); the runtime stage gets only
# the wheels and the built library, and no compiler, lab, matplotlib or scipy.

# --- build ---------------------------------------------------------------------------------------
FROM python:3.11-slim AS build

ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
# make, gcc, libc6-dev: the firmware's host library (libnavmodule.so) for the simulator.
RUN apt-get update \
    && apt-get install -y --no-install-recommends make gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/rovnav
COPY libs/ libs/
COPY services/ services/
COPY firmware/ firmware/
RUN make -C firmware host-lib
# Every service and its dependencies as wheels; the lab (experiments, plots) stays out.
RUN pip wheel --wheel-dir /wheels \
      ./libs/rovnav ./services/sim ./services/gateway ./services/estimator ./services/pilot \
      ./services/video ./services/console ./services/recorder ./services/dvl ./services/usbl \
      ./services/mavlink ./services/tracker ./services/foxglove ./services/launcher

# --- runtime -------------------------------------------------------------------------------------
FROM python:3.11-slim AS runtime

ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# libglib2.0-0: needed by opencv-python-headless (sim camera, video service). No compiler.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

COPY --from=build /wheels /wheels
RUN pip install --no-index --find-links /wheels /wheels/*.whl && rm -rf /wheels

WORKDIR /opt/rovnav
# The simulator's navigation module: the firmware built in the build stage (its sources come
# along so the simulator sees the library is up to date and never compiles at run time).
COPY --from=build /opt/rovnav/firmware/ firmware/
ENV ROVNAV_FIRMWARE_DIR=/opt/rovnav/firmware
# Vehicle descriptions (thruster directions, limits, mounting): rovnav.vehicle finds the
# default here, since a non-editable install has no checkout to look in.
COPY vehicles/ vehicles/
ENV ROVNAV_VEHICLES_DIR=/opt/rovnav/vehicles

RUN if command -v gcc || command -v cc || command -v make; then \
        echo "the runtime stage must not carry a compiler" >&2; exit 1; fi \
    && python -c "import rovnav, rovnav_launcher, rovnav_recorder, rovnav_dvl, rovnav_usbl, rovnav_mavlink, rovnav_tracker, rovnav_foxglove" \
    && python -c "from rovnav_sim.config import SimConfig; from rovnav_sim.world import World; \
assert World(SimConfig()).step(0.1), 'the firmware sends nothing'" \
    && python -c "from rovnav.vehicle import load_vehicle; print(load_vehicle().path)"

# Non-root; dialout and video let the hardware variant open /dev/ttyUSB0 and /dev/video0.
# /data (the recordings volume) belongs to that user, so a named volume starts writable.
RUN useradd --create-home --uid 1000 --groups dialout,video rovnav \
    && mkdir -p /data && chown rovnav:rovnav /data
USER rovnav
WORKDIR /home/rovnav

ENV ROVNAV_CONNECT=tcp/zenoh:7447

# As one container (BlueOS, docker run): the launcher's router on loopback and the services of
# the real vehicle; healthy while the ones that move it are alive. Compose sets a command and
# a healthcheck per service instead.
HEALTHCHECK --interval=10s --timeout=5s --start-period=30s --retries=3 \
    CMD ["rovnav", "health", "--connect", "tcp/127.0.0.1:7447", "gateway", "estimator", "pilot", "console"]
EXPOSE 8080
CMD ["rovnav", "up", "--hardware", "--http-host", "0.0.0.0", "--record", "/data/rovnav.mcap", \
     "--gcs", "udpout:192.168.2.1:14550"]

# --- BlueOS extension metadata (BlueOS reads these labels when it installs the image) ---------
LABEL version="0.1.0"
LABEL permissions='{\
  "ExposedPorts": {"8080/tcp": {}},\
  "HostConfig": {\
    "NetworkMode": "host",\
    "Binds": ["/usr/blueos/extensions/rovnav:/data:rw"],\
    "Devices": [\
      {"PathOnHost": "/dev/ttyUSB0", "PathInContainer": "/dev/ttyUSB0", "CgroupPermissions": "rwm"},\
      {"PathOnHost": "/dev/ttyACM0", "PathInContainer": "/dev/ttyACM0", "CgroupPermissions": "rwm"},\
      {"PathOnHost": "/dev/video0", "PathInContainer": "/dev/video0", "CgroupPermissions": "rwm"}\
    ],\
    "GroupAdd": ["dialout", "video"]\
  }\
}'
LABEL authors='[{"name": "rovnav contributors", "email": ""}]'
LABEL company='{"about": "Navigation and autopilot for tethered mini-ROVs (VideoRay Pro 3)", "name": "rovnav", "email": ""}'
LABEL type="device-integration"
LABEL tags='["navigation", "autopilot", "videoray", "mavlink", "zenoh"]'
LABEL requirements="core >= 1.1"
LABEL org.opencontainers.image.title="rovnav" \
      org.opencontainers.image.description="rovnav: navigation and autopilot services for a tethered mini-ROV"
