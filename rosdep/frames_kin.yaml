# rosdep keys that frames_kin's package.xml uses and rosdistro does not define (yet).
# Add this file to rosdep's sources once per machine (README, "On a robot with apt-installed Jazzy").
python3-rosbags-pip:
  debian:
    pip:
      packages: [rosbags]
  ubuntu:
    pip:
      packages: [rosbags]
