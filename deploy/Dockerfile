# The fleet's one image: every program of the fleet on nothing but the shared libraries they
# link. Built by deploy/build-images from a staged folder (no registry: FROM scratch needs none).
FROM scratch
COPY rootfs/ /
# Empty, nobody's: secure mode's certificate volume is mounted here (deploy/compose.secure.yml).
COPY --chown=65534:65534 certs/ /certs/
# Empty, nobody's: the recorder's volume is mounted here (deploy/compose.yml, `recorder`).
COPY --chown=65534:65534 recordings/ /recordings/
ENV PATH=/usr/local/bin
# Nobody's uid: the programs need no privilege, and write nothing but to stdout/stderr (and the
# recorder to /recordings).
USER 65534:65534
WORKDIR /fleet
LABEL org.opencontainers.image.title="stinger" \
      org.opencontainers.image.description="Stinger fleet: stinger-agent, deployment-robot, support-robot, stingerctl, stinger-router"
