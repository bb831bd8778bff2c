# Ray cluster launcher: atla-ms on machines you already have (provider: local).
#   ray up cluster/onprem.yaml && cluster/submit.sh --rollout-workers 14
cluster_name: atla-ms-onprem
provider:
  type: local
  head_ip: 10.0.0.10          # replace with your head machine
  worker_ips: [10.0.0.11, 10.0.0.12]
auth:
  ssh_user: atla
  ssh_private_key: ~/.ssh/id_ed25519
available_node_types:
  local.cluster.node:
    node_config: {}
    resources: {}
head_node_type: local.cluster.node
setup_commands:
  - cd ~/atla-ms && bash scripts/setup.sh
head_start_ray_commands:
  - ray stop
  # The dashboard stays on 127.0.0.1: reach it through an SSH tunnel (ray dashboard cluster/onprem.yaml).
  - ~/atla-ms/.venv/bin/ray start --head --port=6379 --dashboard-host=127.0.0.1 --resources='{"learner": 1}'
worker_start_ray_commands:
  - ray stop
  - ~/atla-ms/.venv/bin/ray start --address=$RAY_HEAD_IP:6379 --resources='{"rollout": 7}'
