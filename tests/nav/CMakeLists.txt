# tests/nav
