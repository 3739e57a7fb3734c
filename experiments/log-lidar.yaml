# Issue 13's ambition: a trained fuzzy agent that beats the scripted drivers and survives >= 95 %
# of the tasks on `simple` and >= 90 % on the Willow Garage map. Two changes from the variants
# experiment, each measured first on paper.fz (8 seeds, 100 000-200 000 steps):
#   - the lidar scaled by its logarithm (env `lidar_scaling: log`): under the example's linear
#     scaling every reading between a crash and 2 m away takes 15 % of the observation's range,
#     under the log one 54 %, and that is where avoiding happens;
#   - the best actor kept (`eval_every`: 20 held-out tasks every 10 000 steps, best.pt): DDPG's
#     last actor is a draw; one agent that survived 96 % of its training episodes near the end
#     survived 14 % of the evaluation tasks with its last actor.
# The `linear` profile trains the same way on the example's linear scaling: the comparison for
# the first change. The drivers run on the agents' own env (log-scaled too: it changes nothing
# for them, they read ranges back in metres). Paths are relative to this file.
#
#   fuzzynav experiment experiments/log-lidar.yaml --workers 1 --out runs/log-lidar
#   fuzzynav experiment experiments/log-lidar.yaml --workers 1 --profile linear --out runs/log-lidar-linear
#   fuzzynav experiment experiments/log-lidar.yaml --profile quick --out runs/log-lidar-quick
name: log-lidar
description: paper, open-ahead and constant rewards with log-scaled lidar and the best actor kept, against the scripted drivers

rulebooks:
  paper:
    path: ../rulebooks/paper.fz
    paper: {success_rate: 0.71, path_length_m: 35, execution_time_s: 120}
  open-ahead:
    path: ../rulebooks/paper-open-ahead.fz
  constant:
    path: ../rulebooks/constant.fz
    paper: {success_rate: 0.39, path_length_m: 25, execution_time_s: 97}

seeds: [0, 1, 2, 3, 4, 5]

training:
  map: simple
  task: avoid
  preset: matlab
  steps: 200000
  checkpoint_every: 25
  config:
    num_envs: 1
    actor_preactivation_l2: 0.01   # keeps the actor out of tanh's flat tails (docs/results.md)
    eval_every: 10000
    eval_episodes: 20
    env_kwargs: {lidar_scaling: log}

evaluation:
  tasks: 1000
  seed: 12345              # the task starts; the same tasks for every agent and driver
  num_envs: 64
  trajectories: 20
  checkpoint: best
  drivers: [potential field, wall-follow, reflex, circle left, stop]
  maps:
    simple: simple
    complex: complex
    office: office
    willow: {map: ../../shared/maps/willow_garage/willow-2010-02-18-0.10.yaml, optional: true}

trajectories_map: office

profiles:
  linear:                  # the example's linear lidar scaling, everything else the same
    training:
      config:
        env_kwargs: {lidar_scaling: linear}
  quick:                   # shows the pipeline end to end; its numbers are a smoke test
    seeds: [0, 1]
    training:
      steps: 5000
      config: {random_steps: 1000, learning_starts: 1000, eval_every: 2500}
    evaluation:
      tasks: 200
