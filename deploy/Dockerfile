# One image for both: the single-user server of Zero to JupyterHub (the project, its pinned
# requirements, Jupyter Server with Voila as its extension opening the app; deploy/README.md,
# step 2) and a Dask worker or scheduler for the sweeps (lib/explore; deploy/README.md, section 4).
#   docker build -f deploy/Dockerfile -t registry.example.org/archistat/singleuser:0.1.0 .
#   docker run --rm IMAGE dask scheduler                                  # a scheduler
#   docker run --rm IMAGE dask worker tcp://SCHEDULER:8786 --nthreads 1   # a worker
FROM python:3.11-slim

ENV PIP_NO_CACHE_DIR=1 \
    PYTHONUNBUFFERED=1 \
    OPENBLAS_NUM_THREADS=1 \
    JUPYTER_PATH=/srv/archistat/share/jupyter

# OpenCV's headless wheel needs libGL-free system libraries only; libgomp for the solvers.
RUN apt-get update \
 && apt-get install -y --no-install-recommends libgomp1 libglib2.0-0 \
 && rm -rf /var/lib/apt/lists/*

COPY requirements.txt /tmp/requirements.txt
COPY deploy/requirements-hub.txt /tmp/deploy/requirements-hub.txt
RUN pip install -r /tmp/requirements.txt -r /tmp/deploy/requirements-hub.txt

# The app, read-only for the user: documents are saved to the browser, not to the server.
COPY app.ipynb /srv/archistat/app.ipynb
COPY lib /srv/archistat/lib
COPY examples /srv/archistat/examples
COPY share /srv/archistat/share
COPY pyproject.toml /srv/archistat/pyproject.toml
COPY requirements.txt /srv/archistat/requirements.txt
COPY README.md /srv/archistat/README.md
# The project installed in place (editable, as `make run` does): every process imports the same
# `lib` from any folder (a Dask worker, the user's server, its kernels), and the pages still find
# examples/ beside it. Its dependencies are the requirements installed above. Then the static
# files are gzipped beside themselves (lib/serving.py: served compressed, never compressed per visit).
RUN pip install --no-deps -e /srv/archistat \
 && python -m lib.serving precompress
# Voila as the server's extension, the archistat template, kernel culling.
COPY deploy/jupyterhub/jupyter_server_config.py /etc/jupyter/jupyter_server_config.py

# KubeSpawner starts the container as uid 1000 (singleuser.uid) with HOME /home/jovyan.
RUN useradd --create-home --uid 1000 --shell /bin/bash jovyan \
 && cd / && python -c "import lib.widgets.app, lib.serving, lib.explore.tasks, distributed, voila, jupyterhub"
USER 1000
WORKDIR /srv/archistat
ENV HOME=/home/jovyan
EXPOSE 8888
CMD ["jupyterhub-singleuser"]
