// SPDX-License-Identifier: GPL-2.0
/*
 * omega-mpu9150-sim: two MPU-9150s with their FIFOs, on an I2C adapter of
 * their own, for omegad's kernel test (tests/kernel/run-kernel-test.sh).
 *
 * i2c-stub is a register file without the chip's behaviour: no FIFO, no
 * sample clock, no plain I2C transfers. This module is the chip behind the
 * kernel's own i2c-dev and GPIO character device, so that the FIFO path
 * (FIFO_COUNT, bursts from FIFO_R_W in one plain I2C read or in SMBus
 * blocks, overflow) runs against a real kernel:
 *  - two register files at 0x68 and 0x69 with their reset values, DEVICE_RESET
 *    and FIFO_RESET, and INT_STATUS cleared on read (RM 4.16, 4.27, 4.28);
 *  - each chip samples at 1 kHz (or 8 kHz with the DLPF off) / (1 +
 *    SMPLRT_DIV) on the kernel's monotonic clock, off by clock_ppm, into
 *    its 1 024-byte FIFO in register order. A chip's state is a function
 *    of time: each transfer and each FSYNC edge first takes the samples
 *    whose instants have passed, each at its instant, so what a read finds
 *    is what the chip would hold then, with no timer to run late; a full
 *    FIFO drops its oldest bytes and sets FIFO_OFLOW_INT (RM 4.31);
 *  - a GPIO chip of one output line, "FSYNC", wired to both chips' FSYNC
 *    pins: each sample latches whether the pin rose since the sample before
 *    or is high, into bit 0 of the register EXT_SYNC_SET names (RM 4.3);
 *    since each edge first takes the samples before it, every sample sees
 *    the pin as it was at its instant;
 *  - every transfer takes its time on a bus_khz wire (9 bits a byte), as an
 *    adapter's driver sleeps on its interrupt;
 *  - plain_i2c (writable) says whether I2C_FUNCS offers I2C_FUNC_I2C, so
 *    the SMBus fallback runs on the same chips; transfers counts the
 *    adapter's transfers, so a test sees which path a drain took.
 * The samples are a body at rest with Z up: 1 g on Z at the configured
 * range, with one count of noise on X of the accelerometer and the gyro.
 * Register addresses and bits come from mpu9150_registers.h, made from the
 * project's drivers/mpu9150/mpu9150_registers.hpp by run-kernel-test.sh.
 */
#include <linux/delay.h>
#include <linux/gpio/driver.h>
#include <linux/i2c.h>
#include <linux/ktime.h>
#include <linux/math64.h>
#include <linux/module.h>
#include <linux/platform_device.h>
#include <linux/spinlock.h>
#include <linux/version.h>

#include "mpu9150_registers.h"

#define SIM_NAME "omega-mpu9150-sim"
#define SIM_CHIPS 2

static int clock_ppm[SIM_CHIPS];
static int clock_ppm_count;
module_param_array(clock_ppm, int, &clock_ppm_count, 0444);
MODULE_PARM_DESC(clock_ppm, "each chip's clock error in ppm, e.g. 0,5000 (chip 2 0.5 % fast)");

static bool plain_i2c = true;
module_param(plain_i2c, bool, 0644);
MODULE_PARM_DESC(plain_i2c, "I2C_FUNCS offers plain I2C transfers (I2C_RDWR), not SMBus only");

static unsigned int bus_khz = 400;
module_param(bus_khz, uint, 0444);
MODULE_PARM_DESC(bus_khz, "the wire's clock: each transfer takes its bits' time (0: none)");

static unsigned long transfers;
module_param(transfers, ulong, 0444);
MODULE_PARM_DESC(transfers, "transfers the adapter has carried");

static const u8 addresses[SIM_CHIPS] = {kAddressAd0Low, kAddressAd0High};

struct sim_chip {
	u8 regs[kRegisterCount];
	u8 pointer;
	u8 fifo[kFifoBytes];
	unsigned int fifo_head, fifo_size;
	u8 fifo_last;		/* what an empty FIFO repeats (RM 4.31) */
	u16 count_latch;	/* FIFO_COUNT as its high byte's read latched it */
	u64 next_ns;		/* the instant of the next sample */
	u64 samples;
	bool fsync_rose;	/* FSYNC rose since the last sample */
};

static struct sim {
	spinlock_t lock;	/* everything below: transfers and the line */
	struct sim_chip chips[SIM_CHIPS];
	bool level;	/* FSYNC's */
	struct platform_device *pdev;
	struct i2c_adapter adapter;
	struct gpio_chip gpio;
} sim;

static void reset_chip(struct sim_chip *c)
{
	memset(c->regs, 0, sizeof(c->regs));
	c->regs[kRegWhoAmI] = kWhoAmIValue;
	c->regs[kRegPwrMgmt1] = kPwrMgmt1Reset;
	c->fifo_head = 0;
	c->fifo_size = 0;
	c->count_latch = 0;
}

/* The sample period: 1 kHz with the DLPF on, 8 kHz off, divided (RM 4.2). */
static u64 sample_period_ns(const struct sim_chip *c, int ppm)
{
	const u8 dlpf = c->regs[kRegConfig] & 0x07;
	const u64 base = (dlpf == 0 || dlpf == 7) ? 125000 : 1000000;
	const u64 nominal = base * (1 + (u64)c->regs[kRegSmplrtDiv]);

	return div_u64(nominal * 1000000, (u32)(1000000 + ppm));
}

static u8 fsync_register(u8 ext_sync)
{
	if (ext_sync == 1)
		return kRegTempOutL;
	if (ext_sync >= 2 && ext_sync <= 4)
		return kRegGyroXoutH + 1 + 2 * (ext_sync - 2);
	if (ext_sync >= 5 && ext_sync <= 7)
		return kRegAccelXoutH + 1 + 2 * (ext_sync - 5);
	return 0;
}

static void put_word(struct sim_chip *c, u8 reg, s16 value)
{
	c->regs[reg] = (u8)((u16)value >> 8);
	c->regs[reg + 1] = (u8)((u16)value & 0xFF);
}

static void push_fifo(struct sim_chip *c, u8 first, unsigned int length, bool *dropped)
{
	unsigned int i;

	for (i = 0; i < length; ++i) {
		if (c->fifo_size == kFifoBytes) {	/* the oldest byte goes (RM 4.31) */
			c->fifo_head = (c->fifo_head + 1) % kFifoBytes;
			--c->fifo_size;
			*dropped = true;
		}
		c->fifo[(c->fifo_head + c->fifo_size) % kFifoBytes] = c->regs[first + i];
		++c->fifo_size;
	}
}

static void take_sample(struct sim_chip *c)
{
	const u8 afs = (c->regs[kRegAccelConfig] >> kFullScaleShift) & 3;
	const s16 noise = (c->samples & 1) ? 1 : -1;
	const u8 ext_sync = (c->regs[kRegConfig] & kConfigExtSyncMask) >> kConfigExtSyncShift;
	const u8 en = c->regs[kRegFifoEn];
	const u8 tag_reg = fsync_register(ext_sync);
	bool dropped = false;

	put_word(c, kRegAccelXoutH, noise);
	put_word(c, kRegAccelXoutH + 2, 0);
	put_word(c, kRegAccelXoutH + 4, (s16)(16384 >> afs));
	put_word(c, kRegTempOutH, -3920);	/* 25 degC: (25 - 36.53) * 340 (RM 4.18) */
	put_word(c, kRegGyroXoutH, noise);
	put_word(c, kRegGyroXoutH + 2, 0);
	put_word(c, kRegGyroXoutH + 4, 0);
	if (tag_reg != 0)
		c->regs[tag_reg] = (c->regs[tag_reg] & 0xFE) | ((sim.level || c->fsync_rose) ? 1 : 0);
	c->fsync_rose = false;	/* the latch follows the pin again (RM 4.3) */
	++c->samples;
	if (c->regs[kRegIntEnable] & kIntDataRdy)
		c->regs[kRegIntStatus] |= kIntDataRdy;
	if (!(c->regs[kRegUserCtrl] & kUserCtrlFifoEn))
		return;
	/* Register order (RM 4.31); the auxiliary slaves are not modelled. */
	if (en & kFifoEnAccel)
		push_fifo(c, kRegAccelXoutH, 6, &dropped);
	if (en & kFifoEnTemp)
		push_fifo(c, kRegTempOutH, 2, &dropped);
	if (en & kFifoEnXg)
		push_fifo(c, kRegGyroXoutH, 2, &dropped);
	if (en & kFifoEnYg)
		push_fifo(c, kRegGyroXoutH + 2, 2, &dropped);
	if (en & kFifoEnZg)
		push_fifo(c, kRegGyroXoutH + 4, 2, &dropped);
	if (dropped && (c->regs[kRegIntEnable] & kIntFifoOflow))
		c->regs[kRegIntStatus] |= kIntFifoOflow;
}

/* Takes every sample whose instant has come, each at its instant. */
static void catch_up(struct sim_chip *c, u64 now)
{
	const u64 period = sample_period_ns(c, clock_ppm[c - sim.chips]);

	/*
	 * Untouched for long: the samples before the last 2 048 (more than a
	 * FIFO holds, whatever the frame) only fall out of it; skip them,
	 * keeping the clock's phase.
	 */
	if (now > c->next_ns && now - c->next_ns > 4096 * period) {
		const u64 behind = div64_u64(now - c->next_ns, period);

		c->next_ns += (behind - 2048) * period;
	}
	while (c->next_ns <= now) {
		if (!(c->regs[kRegPwrMgmt1] & kPwrMgmt1Sleep))
			take_sample(c);
		c->next_ns += period;
	}
}

static void catch_up_all(u64 now)
{
	unsigned int i;

	for (i = 0; i < SIM_CHIPS; ++i)
		catch_up(&sim.chips[i], now);
}

static bool is_writable(u8 reg)
{
	if (reg >= kRegIntStatus && reg <= kRegExtSensData23)
		return false;
	return reg != kRegI2cMstStatus && reg != kRegI2cSlv4Di && reg != kRegFifoCountH &&
	       reg != kRegFifoCountL && reg != kRegWhoAmI && reg < kRegisterCount;
}

static void write_register(struct sim_chip *c, u8 reg, u8 value)
{
	if (reg == kRegPwrMgmt1 && (value & kPwrMgmt1DeviceReset)) {
		reset_chip(c);	/* DEVICE_RESET clears itself (RM 4.28) */
		return;
	}
	if (reg == kRegUserCtrl) {
		if (value & kUserCtrlFifoReset) {
			c->fifo_head = 0;
			c->fifo_size = 0;
		}
		/* FIFO_RESET, I2C_MST_RESET and SIG_COND_RESET clear themselves (RM 4.27). */
		value &= ~(kUserCtrlFifoReset | kUserCtrlI2cMstReset | kUserCtrlSigCondReset);
	}
	if (reg == kRegSignalPathReset)
		value = 0;
	if (is_writable(reg))
		c->regs[reg] = value;
}

static u8 read_register(struct sim_chip *c, u8 reg)
{
	u8 value;

	switch (reg) {
	case kRegFifoRw:	/* pops a byte; the pointer stays (RM 4.31) */
		if (c->fifo_size > 0) {
			c->fifo_last = c->fifo[c->fifo_head];
			c->fifo_head = (c->fifo_head + 1) % kFifoBytes;
			--c->fifo_size;
		}
		return c->fifo_last;
	case kRegFifoCountH:	/* latches both bytes (RM 4.30) */
		c->count_latch = (u16)c->fifo_size;
		return (u8)(c->count_latch >> 8);
	case kRegFifoCountL:
		return (u8)(c->count_latch & 0xFF);
	case kRegIntStatus:	/* cleared by its read (RM 4.16) */
		value = c->regs[reg];
		c->regs[reg] = 0;
		return value;
	default:
		return c->regs[reg];
	}
}

static void advance_pointer(struct sim_chip *c)
{
	if (c->pointer != kRegFifoRw && c->pointer < kRegisterCount - 1)
		++c->pointer;
}

static struct sim_chip *chip_at(u16 address)
{
	unsigned int i;

	for (i = 0; i < SIM_CHIPS; ++i)
		if (addresses[i] == address)
			return &sim.chips[i];
	return NULL;
}

static int sim_xfer(struct i2c_adapter *adapter, struct i2c_msg *msgs, int num)
{
	unsigned long flags, bits = 2;	/* START and STOP */
	int i, result = num;
	u16 j;

	spin_lock_irqsave(&sim.lock, flags);
	catch_up_all(ktime_get_ns());
	++transfers;
	for (i = 0; i < num; ++i) {
		struct i2c_msg *m = &msgs[i];
		struct sim_chip *c = chip_at(m->addr);

		bits += 9 * (1 + m->len);
		if (!c || (m->flags & I2C_M_TEN)) {
			result = -ENXIO;	/* no acknowledge of the address */
			break;
		}
		if (m->flags & I2C_M_RD) {
			for (j = 0; j < m->len; ++j) {
				m->buf[j] = read_register(c, c->pointer);
				advance_pointer(c);
			}
		} else if (m->len > 0) {
			c->pointer = m->buf[0] < kRegisterCount ? m->buf[0] : 0;
			for (j = 1; j < m->len; ++j) {
				write_register(c, c->pointer, m->buf[j]);
				advance_pointer(c);
			}
		}
	}
	spin_unlock_irqrestore(&sim.lock, flags);
	if (bus_khz > 0) {
		const unsigned long us = DIV_ROUND_UP(bits * 1000, bus_khz);

		usleep_range(us, us + 10);
	}
	return result;
}

static u32 sim_functionality(struct i2c_adapter *adapter)
{
	return I2C_FUNC_SMBUS_EMUL | (READ_ONCE(plain_i2c) ? I2C_FUNC_I2C : 0);
}

static const struct i2c_algorithm sim_algorithm = {
#if LINUX_VERSION_CODE >= KERNEL_VERSION(6, 10, 0)
	.xfer = sim_xfer,
#else
	.master_xfer = sim_xfer,
#endif
	.functionality = sim_functionality,
};

static void set_fsync(bool level)
{
	unsigned long flags;
	unsigned int i;

	spin_lock_irqsave(&sim.lock, flags);
	/* The samples before the edge first: they saw the pin as it was. */
	catch_up_all(ktime_get_ns());
	if (level && !sim.level) {
		for (i = 0; i < SIM_CHIPS; ++i)
			sim.chips[i].fsync_rose = true;
	}
	sim.level = level;
	spin_unlock_irqrestore(&sim.lock, flags);
}

static int fsync_get_direction(struct gpio_chip *gc, unsigned int offset)
{
	return GPIO_LINE_DIRECTION_OUT;
}

static int fsync_direction_input(struct gpio_chip *gc, unsigned int offset)
{
	return -EINVAL;	/* the host drives FSYNC; nothing drives it back */
}

static int fsync_direction_output(struct gpio_chip *gc, unsigned int offset, int value)
{
	set_fsync(value != 0);
	return 0;
}

static int fsync_get(struct gpio_chip *gc, unsigned int offset)
{
	return READ_ONCE(sim.level);
}

#if LINUX_VERSION_CODE >= KERNEL_VERSION(6, 17, 0)
static int fsync_set(struct gpio_chip *gc, unsigned int offset, int value)
{
	set_fsync(value != 0);
	return 0;
}
#else
static void fsync_set(struct gpio_chip *gc, unsigned int offset, int value)
{
	set_fsync(value != 0);
}
#endif

static const char *const fsync_names[] = {"FSYNC"};

static int __init sim_init(void)
{
	const u64 now = ktime_get_ns();
	unsigned int i;
	int err;

	spin_lock_init(&sim.lock);
	for (i = 0; i < SIM_CHIPS; ++i) {
		struct sim_chip *c = &sim.chips[i];

		if (clock_ppm[i] <= -100000 || clock_ppm[i] >= 100000)
			return -EINVAL;
		reset_chip(c);
		c->next_ns = now + sample_period_ns(c, clock_ppm[i]);
	}
	sim.pdev = platform_device_register_simple(SIM_NAME, PLATFORM_DEVID_NONE, NULL, 0);
	if (IS_ERR(sim.pdev))
		return PTR_ERR(sim.pdev);

	sim.adapter.owner = THIS_MODULE;
	sim.adapter.algo = &sim_algorithm;
	sim.adapter.dev.parent = &sim.pdev->dev;
	strscpy(sim.adapter.name, "omega MPU-9150 FIFO sim", sizeof(sim.adapter.name));
	err = i2c_add_adapter(&sim.adapter);
	if (err)
		goto no_adapter;

	sim.gpio.label = SIM_NAME;
	sim.gpio.parent = &sim.pdev->dev;
	sim.gpio.owner = THIS_MODULE;
	sim.gpio.base = -1;
	sim.gpio.ngpio = 1;
	sim.gpio.names = fsync_names;
	sim.gpio.can_sleep = false;
	sim.gpio.get_direction = fsync_get_direction;
	sim.gpio.direction_input = fsync_direction_input;
	sim.gpio.direction_output = fsync_direction_output;
	sim.gpio.get = fsync_get;
	sim.gpio.set = fsync_set;
	err = gpiochip_add_data(&sim.gpio, NULL);
	if (err)
		goto no_gpio;
	return 0;

no_gpio:
	i2c_del_adapter(&sim.adapter);
no_adapter:
	platform_device_unregister(sim.pdev);
	return err;
}

static void __exit sim_exit(void)
{
	gpiochip_remove(&sim.gpio);
	i2c_del_adapter(&sim.adapter);
	platform_device_unregister(sim.pdev);
}

module_init(sim_init);
module_exit(sim_exit);
MODULE_DESCRIPTION("Two MPU-9150s with FIFOs behind an I2C adapter, and their FSYNC line");
MODULE_LICENSE("GPL");
