# Navigation-module firmware (AT90CAN32). `make` builds the AVR application and bootloader and
# checks the budget; `make test` runs the C unit tests on the host and on an AVR core under
# simavr; `make budget` adds the master-routine timing; `make host-lib` builds the simulator's
# shared library. See README.md.

MCU        ?= at90can32
SIM_MCU    ?= atmega128# closest core simavr has (no at90can): same AVR core and timers
F_CPU      ?= 16000000UL
BUILD      ?= build
PYTHON     ?= python3
CANTOOLS   ?= $(firstword $(wildcard ../.venv/bin/cantools) cantools)
NAV_DBC    := ../libs/rovnav/src/rovnav/protocol/navmodule.dbc
BOOT_DBC   := bootloader.dbc

AVR_CC     ?= avr-gcc
AVR_OBJCOPY?= avr-objcopy
AVR_SIZE   ?= avr-size
SIMAVR     ?= simavr
HOST_CC    ?= cc

APP_BUDGET_FLASH := 28672
APP_BUDGET_RAM   := 1536
BOOT_BUDGET_FLASH:= 4096
BOOT_START       := 0x7000

CORE_SRC := src/app/adis.c src/app/commands.c src/app/compass.c src/app/nav_app.c \
            src/app/ratediv.c src/boot/bootflow.c src/gen/navmodule.c
BOOT_SRC := src/boot/bootflow.c src/boot/bootproto.c src/gen/bootloader.c
AVR_APP_HAL := src/hal/avr/hal_avr.c src/hal/avr/avr_can.c src/hal/avr/main_avr.c
AVR_BOOT_HAL := src/hal/avr/boot_main_avr.c src/hal/avr/avr_can.c
HOST_SRC := $(CORE_SRC) src/boot/bootproto.c src/gen/bootloader.c src/hal/host/hal_host.c
UNIT_TESTS := tests/unit/fake_world.c tests/unit/test_adis.c tests/unit/test_compass.c tests/unit/test_ratediv.c \
              tests/unit/test_app.c
UNIT_HOST_ONLY := tests/unit/test_boot.c
HEADERS := $(wildcard src/*/*.h src/hal/*/*.h tests/unit/*.h)

WARN      := -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Werror
AVR_FLAGS := -std=gnu11 -Os -mmcu=$(MCU) -DF_CPU=$(F_CPU) $(WARN) -ffunction-sections \
             -fdata-sections -fshort-enums
AVR_LD    := -Wl,--gc-sections
HOST_FLAGS:= -std=c11 -O2 -g $(WARN) -fPIC

.PHONY: all avr test host-test simavr-test budget host-lib generate check-generated clean

all: avr
	@$(PYTHON) tools/budget.py --size $(AVR_SIZE) --app $(BUILD)/avr/navmodule.elf \
	    --boot $(BUILD)/avr/bootloader.elf --app-flash $(APP_BUDGET_FLASH) \
	    --app-ram $(APP_BUDGET_RAM) --boot-flash $(BOOT_BUDGET_FLASH)

avr: $(BUILD)/avr/navmodule.hex $(BUILD)/avr/bootloader.hex

$(BUILD)/avr/navmodule.elf: $(CORE_SRC) $(AVR_APP_HAL) $(HEADERS)
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_FLAGS) $(AVR_LD) -o $@ $(CORE_SRC) $(AVR_APP_HAL)

$(BUILD)/avr/bootloader.elf: $(BOOT_SRC) $(AVR_BOOT_HAL) $(HEADERS)
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_FLAGS) $(AVR_LD) -Wl,--section-start=.text=$(BOOT_START) -o $@ \
	    $(BOOT_SRC) $(AVR_BOOT_HAL)

%.hex: %.elf
	$(AVR_OBJCOPY) -O ihex -R .eeprom $< $@

# --- host ----------------------------------------------------------------------------------
host-lib: $(BUILD)/host/libnavmodule.so

$(BUILD)/host/libnavmodule.so: $(HOST_SRC) src/hal/host/host_module.c $(HEADERS)
	@mkdir -p $(@D)
	@# built aside and renamed: a process loading the library never maps a half-written file
	$(HOST_CC) $(HOST_FLAGS) -shared -o $@.$$$$.tmp $(HOST_SRC) src/hal/host/host_module.c && mv -f $@.$$$$.tmp $@

$(BUILD)/host/unit_tests: $(HOST_SRC) src/hal/host/host_module.c $(UNIT_TESTS) $(UNIT_HOST_ONLY) tests/unit/main.c $(HEADERS)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_FLAGS) -DTT_HOST_ONLY_TESTS -o $@ $(HOST_SRC) src/hal/host/host_module.c \
	    $(UNIT_TESTS) $(UNIT_HOST_ONLY) tests/unit/main.c

host-test: $(BUILD)/host/unit_tests
	$(BUILD)/host/unit_tests

# --- simavr ----------------------------------------------------------------------------------
SIM_FLAGS := -std=gnu11 -Os -mmcu=$(SIM_MCU) -DF_CPU=$(F_CPU) $(WARN) -ffunction-sections \
             -fdata-sections -fshort-enums -Wl,--gc-sections

$(BUILD)/simavr/unit_tests.elf: $(HOST_SRC) $(UNIT_TESTS) tests/unit/main.c tests/simavr/uart_out.c $(HEADERS)
	@mkdir -p $(@D)
	$(AVR_CC) $(SIM_FLAGS) -DHOST_FLASH_BYTES=256u -DHOST_EEPROM_BYTES=64u -DTT_AVR -o $@ $(HOST_SRC) $(UNIT_TESTS) \
	    tests/unit/main.c tests/simavr/uart_out.c

$(BUILD)/simavr/bench.elf: $(CORE_SRC) src/hal/simavr/hal_bench.c tests/simavr/bench_main.c tests/simavr/uart_out.c $(HEADERS)
	@mkdir -p $(@D)
	$(AVR_CC) $(SIM_FLAGS) -o $@ $(CORE_SRC) src/hal/simavr/hal_bench.c tests/simavr/bench_main.c \
	    tests/simavr/uart_out.c

simavr-test: $(BUILD)/simavr/unit_tests.elf
	$(PYTHON) tools/run_simavr.py --simavr $(SIMAVR) --mcu $(SIM_MCU) $<

test: host-test simavr-test check-generated

budget: all $(BUILD)/simavr/bench.elf
	$(PYTHON) tools/run_simavr.py --simavr $(SIMAVR) --mcu $(SIM_MCU) --bench $(BUILD)/simavr/bench.elf

# --- generated code from the DBCs ---------------------------------------------------------------
generate:
	$(CANTOOLS) generate_c_source --no-floating-point-numbers -o src/gen $(NAV_DBC)
	$(CANTOOLS) generate_c_source --no-floating-point-numbers -o src/gen $(BOOT_DBC)

check-generated:
	$(PYTHON) tools/check_generated.py --cantools $(CANTOOLS) $(NAV_DBC) $(BOOT_DBC)

clean:
	rm -rf $(BUILD)
