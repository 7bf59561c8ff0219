# One image for every rovnav service; docker-compose.yml picks the module per container.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# libglib2.0-0: needed by opencv-python-headless (sim camera, video service).
# make, gcc, libc6-dev: the simulator runs the navigation module's firmware, built for the host.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libglib2.0-0 make gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/rovnav
COPY libs/ libs/
COPY services/ services/
COPY lab/ lab/
COPY firmware/ firmware/
# Vehicle descriptions (thruster directions, limits, mounting): rovnav.vehicle finds the
# default here, since a non-editable install has no checkout to look in.
COPY vehicles/ vehicles/
ENV ROVNAV_VEHICLES_DIR=/opt/rovnav/vehicles
# The simulator's navigation module: the firmware compiled for the host (libnavmodule.so),
# built here so the sim never compiles at run time (its user cannot write /opt/rovnav).
ENV ROVNAV_FIRMWARE_DIR=/opt/rovnav/firmware
RUN make -C firmware host-lib
RUN pip install \
      ./libs/rovnav \
      ./services/sim \
      ./services/gateway \
      ./services/estimator \
      ./services/pilot \
      ./services/video \
      ./services/console \
      ./services/recorder \
      ./services/dvl \
      ./services/usbl \
      ./services/mavlink \
      ./services/tracker \
      ./services/foxglove \
      ./services/launcher \
      ./lab \
    && python -c "import rovnav, rovnav_launcher, rovnav_recorder, rovnav_dvl, rovnav_usbl, rovnav_mavlink, rovnav_tracker, rovnav_foxglove" \
    && python -c "from rovnav_sim.config import SimConfig; from rovnav_sim.world import World; \
assert World(SimConfig()).step(0.1), 'the firmware sends nothing'"
# The default vehicle file is where rovnav.vehicle looks for it (ROVNAV_VEHICLES_DIR above).
RUN python -c "from rovnav.vehicle import load_vehicle; print(load_vehicle().path)"

# Non-root; dialout and video let the hardware variant open /dev/ttyUSB0 and /dev/video0.
RUN useradd --create-home --uid 1000 --groups dialout,video rovnav \
    && mkdir -p /data && chown rovnav:rovnav /data
USER rovnav
WORKDIR /home/rovnav

ENV ROVNAV_CONNECT=tcp/zenoh:7447
CMD ["rovnav", "--help"]
