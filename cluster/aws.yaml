# Ray cluster launcher: atla-ms on AWS. CPU rollout nodes plus an optional GPU learner node.
#   ray up cluster/aws.yaml && cluster/submit.sh --task push --method atla --rollout-workers 30
cluster_name: atla-ms
max_workers: 8
provider:
  type: aws
  region: us-west-2
  cache_stopped_nodes: false
auth:
  ssh_user: ubuntu
available_node_types:
  head:
    # The driver and the learner actor live here ("learner" resource).
    node_config: {InstanceType: m6i.2xlarge}
    resources: {learner: 1}
  cpu_rollout:
    # Each rollout actor takes one CPU and one "rollout" unit: 16 actors per node.
    node_config: {InstanceType: c6i.4xlarge}
    resources: {rollout: 16}
    min_workers: 1
    max_workers: 6
  gpu_learner:
    # Optional: a GPU node for the learner (and ManiSkill's GPU sim, see docs/scaling.md).
    node_config: {InstanceType: g5.2xlarge}
    resources: {learner_gpu: 1}
    min_workers: 0
    max_workers: 1
head_node_type: head
setup_commands:
  # scripts/setup.sh installs the Vulkan driver, the CPU torch build and the project.
  - cd ~ && (test -d atla-ms || git clone https://example.invalid/atla-ms.git) && cd atla-ms && bash scripts/setup.sh
head_start_ray_commands:
  - ray stop
  - ~/atla-ms/.venv/bin/ray start --head --port=6379 --dashboard-host=127.0.0.1 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ray stop
  - ~/atla-ms/.venv/bin/ray start --address=$RAY_HEAD_IP:6379
