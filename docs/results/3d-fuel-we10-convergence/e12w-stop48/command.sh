#!/bin/sh
# 12-per-d0 3D fuel drop, two levels, current defaults, to 1.6 t* after the load (issue 18 item 4: the first maximum)
exec /tmp/dropsph-s46 run /work/main/cases/paper/fuel-u22.5.toml --out /work/runs/s48/e12w \
 --set droplet.resolution=12 --set droplet.channel_length=11.0 --set droplet.position=3.6 \
 --set droplet.symmetry=quarter --set droplet.relax_time=1.15e-5 --set droplet.load_duration=1.6 \
 --set droplet.levels=2 --set droplet.transition=4.0 --set droplet.ramp_inside=0.75 \
 --set "droplet.fine_region=[0.6,1.6,1.8]" --set case.frame_interval=1.7e-6 --set case.checkpoint_wall_interval=600 "$@"
