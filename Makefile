# Quick start: `make run` (the closed loop, DDS mode) and `make test` (the whole suite).
# Each target makes its own virtualenv on first use and installs what it needs.
PYTHON ?= python3
ARGS ?=
RUN_VENV := .venv-run
TEST_VENV := .venv-test
LOOPBACK := file://$(CURDIR)/config/cyclonedds_loopback.xml

.PHONY: run test bench figures clean

$(RUN_VENV)/.installed: setup.py package.xml
	$(PYTHON) -m venv $(RUN_VENV)
	$(RUN_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(RUN_VENV)/bin/python -m pip install --quiet -e '.[plot]'
	touch $@

$(TEST_VENV)/.installed: setup.py package.xml
	$(PYTHON) -m venv $(TEST_VENV)
	$(TEST_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(TEST_VENV)/bin/python -m pip install --quiet -e '.[test]'
	touch $@

# DDS mode on the loopback-only config and a domain of its own (random, printed).
run: $(RUN_VENV)/.installed
	env -u ROS_DOMAIN_ID CYCLONEDDS_URI=$(LOOPBACK) NAO_COM_IK_BACKEND=dds \
		$(RUN_VENV)/bin/python -m nao_com_ik_ros.demo_commander $(ARGS)

test: $(TEST_VENV)/.installed
	CYCLONEDDS_URI=$(LOOPBACK) NAO_COM_IK_BACKEND=dds $(TEST_VENV)/bin/python -m pytest -q test

bench: $(RUN_VENV)/.installed
	$(RUN_VENV)/bin/python -m nao_com_ik_ros bench
	CYCLONEDDS_URI=$(LOOPBACK) NAO_COM_IK_BACKEND=dds $(RUN_VENV)/bin/python -m nao_com_ik_ros.node_benchmark

figures: $(RUN_VENV)/.installed
	CYCLONEDDS_URI=$(LOOPBACK) NAO_COM_IK_BACKEND=dds $(RUN_VENV)/bin/python -m nao_com_ik_ros.visualization.make_figures docs/figures

clean:
	rm -rf $(RUN_VENV) $(TEST_VENV) build *.egg-info .pytest_cache

# Side by side with the peer IK libraries placo and pink (tools/compare_peers.py), in a
# virtualenv of its own: placo 0.10.2 brings pin 3.8, which pin-pink accepts too.
PEERS_VENV := .venv-peers

$(PEERS_VENV)/.installed: setup.py package.xml
	$(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(PEERS_VENV)/bin/python -m pip install --quiet placo==0.10.2 pin-pink==4.4.0 daqp numpy scipy
	$(PEERS_VENV)/bin/python -m pip install --quiet --no-deps -e .
	touch $@

.PHONY: bench-peers
bench-peers: $(PEERS_VENV)/.installed
	$(PEERS_VENV)/bin/python tools/compare_peers.py $(ARGS)
