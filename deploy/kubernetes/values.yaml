# Zero to JupyterHub (Helm chart `jupyterhub/jupyterhub`, https://z2jh.jupyter.org) for a class:
#   helm upgrade --install archistat jupyterhub/jupyterhub --namespace archistat --create-namespace \
#     --values deploy/kubernetes/values.yaml
# Every key below is one the chart defines (tests/deploy/test_deploy_config.py checks them
# against the chart's values.schema.yaml); deploy/README.md walks through the steps.

hub:
  config:
    JupyterHub:
      # An anonymous public demo: each visitor a temporary user. For a course in an LMS use
      # ltiauthenticator.lti13.auth.LTI13Authenticator and its LTI13Authenticator section
      # (deploy/README.md).
      authenticator_class: tmp
      # A class arriving at once: start up to 50 servers in parallel.
      concurrent_spawn_limit: 50
    Authenticator:
      allow_all: true

proxy:
  service:
    type: LoadBalancer

singleuser:
  image:
    # Built from deploy/Dockerfile and pushed to your registry (deploy/README.md, step 2).
    name: registry.example.org/archistat/singleuser
    tag: "0.1.0"
    pullPolicy: IfNotPresent
  # The app, through Voila: the image's /etc/jupyter/jupyter_server_config.py enables it.
  defaultUrl: /voila/render/app.ipynb
  # Enforced by Kubernetes: the pod is killed past the memory limit and throttled at the
  # CPU limit. One user's kernel with one tab open is about 160 MB RSS (benchmarks/serving.py);
  # all four tabs and a solver run need more.
  memory:
    limit: 1G
    guarantee: 384M
  cpu:
    limit: 1.0
    guarantee: 0.1
  # The demo keeps nothing between visits (documents save to the browser): no volume per user.
  storage:
    type: none
  startTimeout: 300
  extraEnv:
    OPENBLAS_NUM_THREADS: "1"

cull:
  enabled: true
  timeout: 900        # stop a server idle for 15 minutes
  every: 60
  users: true         # temporary users are not coming back: remove them too

scheduling:
  # Pack users tightly so that a cluster autoscaler can remove empty nodes after class.
  userScheduler:
    enabled: true
  # Placeholder pods hold room for a class that arrives at once: real users evict them (lower
  # priority), and the autoscaler adds nodes for the evicted placeholders ahead of demand.
  # Scale to the class size before it starts: kubectl scale sts/user-placeholder --replicas=30
  podPriority:
    enabled: true
  userPlaceholder:
    enabled: true
    replicas: 30

prePuller:
  # Pull the single-user image on every node before users arrive (and on new nodes).
  hook:
    enabled: true
  continuous:
    enabled: true
