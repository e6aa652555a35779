/*
 * rrr_sim: runs the rrr_servo firmware ELF on a simulated ATmega328P (16 MHz, libsimavr),
 * bridges UART0 to a pseudo-terminal and logs every edge on the servo pins.
 *
 * usage: rrr_sim [-l PULSE_LOG] [-f] [-t SECONDS] FIRMWARE.elf
 *   -l PULSE_LOG  write "cycle pin level" per edge of D9/D10/D11 (PB1/PB2/PB3); cycle counts
 *                 are simulated CPU cycles at 16 MHz (cycle / 16 = microseconds). A line
 *                 "cycle 0 0" every 10 ms of simulated time tells how far the simulation got.
 *   -f            run as fast as the host allows (default: throttle to real time, so the
 *                 firmware's millis() and the host's clock agree)
 *   -t SECONDS    stop after this much simulated time (default: run until SIGINT/SIGTERM)
 *
 * SIGUSR1 resets the MCU, as the reset button or a brown-out would: the firmware restarts and
 * prints its banner, with its default settings.
 *
 * Prints "PTY <path>" on stdout once the serial bridge is up (open that path at any baud rate),
 * and "SPEED <simulated seconds> <wall seconds>" when it stops.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <avr_ioport.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <parts/uart_pty.h>

#define CPU_HZ 16000000UL
#define THROTTLE_CYCLES 8000 /* check the wall clock every 0.5 ms of simulated time */
#define TICK_CYCLES 160000   /* a time line in the pulse log every 10 ms of simulated time */

static volatile sig_atomic_t stop_requested = 0;
static volatile sig_atomic_t reset_requested = 0;
static FILE *pulse_log = NULL;
static uint32_t pin_level[3] = {0, 0, 0};
static const int ARDUINO_PIN[3] = {9, 10, 11};
static avr_t *the_avr = NULL; /* the one simulated MCU, read by the pin hook for time stamps */

static void on_signal(int signum) {
	(void)signum;
	stop_requested = 1;
}

static void on_reset_signal(int signum) {
	(void)signum;
	reset_requested = 1;
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param) {
	int channel = (int)(intptr_t)param;
	(void)irq;
	value = value ? 1 : 0;
	if (value == pin_level[channel]) return;
	pin_level[channel] = value;
	if (pulse_log)
		fprintf(pulse_log, "%llu %d %u\n", (unsigned long long)the_avr->cycle,
			ARDUINO_PIN[channel], value);
}

static double wall_seconds(void) {
	struct timespec now;
	clock_gettime(CLOCK_MONOTONIC, &now);
	return now.tv_sec + now.tv_nsec * 1e-9;
}

static void usage(const char *program) {
	fprintf(stderr, "usage: %s [-l PULSE_LOG] [-f] [-t SECONDS] FIRMWARE.elf\n", program);
	exit(2);
}

int main(int argc, char *argv[]) {
	const char *log_path = NULL;
	int fast = 0;
	double stop_after_s = 0.0;
	int option;
	while ((option = getopt(argc, argv, "l:ft:")) != -1) {
		switch (option) {
		case 'l': log_path = optarg; break;
		case 'f': fast = 1; break;
		case 't': stop_after_s = atof(optarg); break;
		default: usage(argv[0]);
		}
	}
	if (optind != argc - 1) usage(argv[0]);

	elf_firmware_t firmware;
	memset(&firmware, 0, sizeof(firmware));
	if (elf_read_firmware(argv[optind], &firmware) != 0) {
		fprintf(stderr, "rrr_sim: cannot read ELF %s\n", argv[optind]);
		return 1;
	}
	strcpy(firmware.mmcu, "atmega328p");
	firmware.frequency = CPU_HZ;
	avr_t *avr = avr_make_mcu_by_name(firmware.mmcu);
	if (!avr) {
		fprintf(stderr, "rrr_sim: simavr has no atmega328p core\n");
		return 1;
	}
	avr_init(avr);
	avr_load_firmware(avr, &firmware);
	avr->frequency = CPU_HZ;
	the_avr = avr;

	if (log_path) {
		pulse_log = fopen(log_path, "w");
		if (!pulse_log) {
			fprintf(stderr, "rrr_sim: cannot write %s: %s\n", log_path, strerror(errno));
			return 1;
		}
		setvbuf(pulse_log, NULL, _IOLBF, 0);
	}
	for (int channel = 0; channel < 3; channel++) {
		avr_irq_t *irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'),
					       IOPORT_IRQ_PIN1 + channel);
		avr_irq_register_notify(irq, on_pin, (void *)(intptr_t)channel);
	}

	struct sigaction action;
	memset(&action, 0, sizeof(action));
	action.sa_handler = on_signal;
	sigaction(SIGINT, &action, NULL);
	sigaction(SIGTERM, &action, NULL);
	action.sa_handler = on_reset_signal;
	sigaction(SIGUSR1, &action, NULL);

	/* uart_pty prints its own chatter on stdout; ours is the one line starting with "PTY ". */
	static uart_pty_t uart;
	uart_pty_init(avr, &uart);
	uart_pty_connect(&uart, '0');
	printf("PTY %s\n", uart.pty.slavename);
	fflush(stdout);

	const double start_wall = wall_seconds();
	const avr_cycle_count_t stop_cycle = (avr_cycle_count_t)(stop_after_s * CPU_HZ);
	avr_cycle_count_t next_check = THROTTLE_CYCLES, next_tick = 0;
	int state = cpu_Running;
	while (!stop_requested && state != cpu_Done && state != cpu_Crashed) {
		if (reset_requested) {
			reset_requested = 0;
			avr_reset(avr);
			state = cpu_Running;
		}
		state = avr_run(avr);
		if (avr->cycle < next_check) continue;
		next_check = avr->cycle + THROTTLE_CYCLES;
		if (pulse_log && avr->cycle >= next_tick) {
			fprintf(pulse_log, "%llu 0 0\n", (unsigned long long)avr->cycle);
			next_tick += TICK_CYCLES;
		}
		if (stop_cycle && avr->cycle >= stop_cycle) break;
		if (fast) continue;
		double ahead_s = (double)avr->cycle / CPU_HZ - (wall_seconds() - start_wall);
		if (ahead_s > 0.001) {
			struct timespec pause = {0, (long)(ahead_s * 1e9)};
			nanosleep(&pause, NULL);
		}
	}
	double simulated_s = (double)avr->cycle / CPU_HZ;
	printf("SPEED %.6f %.6f\n", simulated_s, wall_seconds() - start_wall);
	if (state == cpu_Crashed) fprintf(stderr, "rrr_sim: the firmware crashed\n");
	fflush(stdout);
	if (pulse_log) fclose(pulse_log);
	/* no uart_pty_stop(): its pthread_kill() can miss the thread between two select() calls
	 * and then the join waits forever; exiting ends the bridge thread just as well. */
	return state == cpu_Crashed ? 1 : 0;
}
