# systemd units, installed by cmake --install.
