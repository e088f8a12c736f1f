#!/usr/bin/python3
"""META.csv (image,altitude_m,tilt_deg) for HIT-UAV frames from their file names, which the dataset
defines as scenario_altitude_angle_weather_frame (angle = camera angle from the horizontal, 90 = down).
Usage: hituav_meta.py IMAGE... > META.csv   (or --list SPLIT.txt to name frames by split list)
"""
import os
import sys


def main():
    args = sys.argv[1:]
    names = []
    if args[:1] == ["--list"]:
        names = [ln.strip() + ".jpg" for ln in open(args[1]) if ln.strip()]
    else:
        names = [os.path.basename(a) for a in args]
    print("image,altitude_m,tilt_deg")
    for n in names:
        parts = os.path.splitext(n)[0].split("_")
        if len(parts) != 5:
            print(f"{n}: expected a HIT-UAV name scenario_altitude_angle_weather_frame", file=sys.stderr)
            return 2
        print(f"{n},{int(parts[1])},{int(parts[2])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
