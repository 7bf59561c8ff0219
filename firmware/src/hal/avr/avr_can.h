/*
 * avr_can.h - AT90CAN32 CAN controller: bit timing and MOb access shared by the application
 * HAL and the bootloader.
 *
 * 250 kbit/s from a 16 MHz crystal (datasheet table "CAN bit timing", 16 TQ per bit):
 * TQ = (BRP+1)/16 MHz = 0.25 us with BRP = 3; bit = SYNC 1 + PRS 7 + PHS1 4 + PHS2 4 = 16 TQ
 * = 4 us; sampling 3 times at 75 %.
 */
#ifndef ROVNAV_AVR_CAN_H
#define ROVNAV_AVR_CAN_H

#include <stdbool.h>
#include <stdint.h>

#define AVR_CANBT1 0x06u /* BRP = 3 */
#define AVR_CANBT2 0x0Cu /* SJW = 1 TQ, PRS = 7 TQ */
#define AVR_CANBT3 0x37u /* PHS2 = 4 TQ, PHS1 = 4 TQ, SMP = 3 samples */

#define AVR_CAN_TX_MOBS 6u /* MObs 0..5 transmit */
#define AVR_CAN_RX_FIRST 6u
#define AVR_CAN_RX_MOBS 4u /* MObs 6..9 receive everything (mask 0) */

/* Reset the controller, set the bit timing, arm the receive MObs, enable. `rx_interrupts`
 * enables the receive interrupt (the bootloader polls instead). */
void avr_can_init(bool rx_interrupts);
/* Load a free transmit MOb; false when all are busy. Interrupt-safe (saves CANPAGE). */
bool avr_can_send(uint16_t id, const uint8_t *data, uint8_t len);
/* Take one received frame if a receive MOb holds one (re-arms it). */
bool avr_can_receive(uint16_t *id, uint8_t *data, uint8_t *len);
/* True while any transmit MOb is still waiting to send. */
bool avr_can_tx_pending(void);

#endif
