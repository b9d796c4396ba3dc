#!/bin/sh
# 24-per-d0 3D fuel drop, two levels, stop-43 defaults (issue 18 item 4)
exec /tmp/dropsph-s44 run /work/main/cases/paper/fuel-u22.5.toml --out /work/runs/s44/c24 \
 --set droplet.resolution=24 --set droplet.channel_length=11.0 --set droplet.position=3.6 \
 --set droplet.symmetry=quarter --set droplet.relax_time=1.15e-5 --set droplet.load_duration=0.55 \
 --set droplet.levels=2 --set droplet.transition=4.0 --set droplet.ramp_inside=0.75 \
 --set case.end_time=3.0e-5 --set case.frame_interval=8.5e-7 --set case.checkpoint_wall_interval=600 "$@"
