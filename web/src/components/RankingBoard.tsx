// The ranking: a pool of unranked labels and a sortable list, best first. Labels reach the list
// by dragging or by pressing Enter on them; inside the list they are reordered by dragging or by
// keyboard (Space picks up, arrows move, Space drops, Escape cancels). The keyboard moves are
// plain state changes made in the key event itself: dnd-kit's keyboard sensor moved by measured
// element rectangles, which are measured a frame after the pick-up, so on a machine drawing 2
// frames a second an arrow pressed within that frame moved nothing and the drop kept the order.
import {
  closestCenter,
  DndContext,
  PointerSensor,
  pointerWithin,
  useDraggable,
  useDroppable,
  useSensor,
  useSensors,
  type Announcements,
  type CollisionDetection,
  type DragEndEvent,
  type UniqueIdentifier,
} from "@dnd-kit/core";
import { SortableContext, useSortable, verticalListSortingStrategy } from "@dnd-kit/sortable";
import { CSS } from "@dnd-kit/utilities";
import { useCallback, useEffect, useRef, useState, type KeyboardEvent, type PointerEventHandler } from "react";
import { moveTo, place, unplace, type RankingState } from "../lib/ranking";
import { texts } from "../texts";

const RANKED = "ranked-list";
const POOL = "unranked-pool";

interface Props {
  state: RankingState;
  onChange: (s: RankingState) => void;
}

// Prefer the item under the pointer over the list around it; keyboard drags have no pointer and
// fall back to the nearest item.
const collision: CollisionDetection = (args) => {
  const hits = pointerWithin(args);
  if (hits.length) return hits.filter((h) => h.id !== RANKED && h.id !== POOL).concat(hits).slice(0, 1);
  return closestCenter(args);
};

function rankOf(state: RankingState, id: UniqueIdentifier): number {
  return state.ranked.indexOf(String(id)) + 1;
}

/** A label picked up by keyboard, and the order to go back to on Escape. */
interface Picked {
  label: string;
  original: readonly string[];
}

export function RankingBoard({ state, onChange }: Props) {
  const sensors = useSensors(useSensor(PointerSensor, { activationConstraint: { distance: 4 } }));
  const [picked, setPicked] = useState<Picked | null>(null);
  const [said, setSaid] = useState("");

  // Keyboard reordering: each key is one synchronous state change, whatever the frame rate.
  const onHandleKey = (label: string, e: KeyboardEvent<HTMLButtonElement>) => {
    const at = state.ranked.indexOf(label);
    if (e.key === " " || e.key === "Enter") {
      e.preventDefault();
      if (picked?.label === label) {
        setPicked(null);
        setSaid(texts.dnd.dropped(label, at + 1));
      } else {
        setPicked({ label, original: [...state.ranked] });
        setSaid(texts.dnd.picked(label));
      }
    } else if (picked?.label === label && (e.key === "ArrowUp" || e.key === "ArrowDown")) {
      e.preventDefault();
      const to = Math.max(0, Math.min(state.ranked.length - 1, at + (e.key === "ArrowUp" ? -1 : 1)));
      if (to !== at) onChange(moveTo(state, label, to));
      setSaid(texts.dnd.over(label, to + 1));
    } else if (picked?.label === label && e.key === "Escape") {
      e.preventDefault();
      onChange({ ...state, ranked: [...picked.original] });
      setPicked(null);
      setSaid(texts.dnd.cancelled(label));
    }
  };
  // A label moved by keyboard keeps the focus (React moves its element in the list).
  useEffect(() => {
    if (picked) document.querySelector<HTMLElement>(`[data-testid="ranked-${picked.label}"]`)?.focus();
  }, [picked, state]);

  const announcements: Announcements = {
    onDragStart: ({ active }) => texts.dnd.picked(String(active.id)),
    onDragOver: ({ active, over }) =>
      over && state.ranked.includes(String(over.id))
        ? texts.dnd.over(String(active.id), rankOf(state, over.id))
        : undefined,
    onDragEnd: ({ active, over }) =>
      over && state.ranked.includes(String(over.id))
        ? texts.dnd.dropped(String(active.id), rankOf(state, over.id))
        : texts.dnd.droppedOutside(String(active.id)),
    onDragCancel: ({ active }) => texts.dnd.cancelled(String(active.id)),
  };

  const onDragEnd = ({ active, over }: DragEndEvent) => {
    if (!over) return;
    const label = String(active.id);
    const target = String(over.id);
    if (target === POOL || state.unranked.includes(target)) onChange(unplace(state, label));
    else if (target === RANKED) onChange(place(state, label));
    else if (state.ranked.includes(label)) onChange(moveTo(state, label, state.ranked.indexOf(target)));
    else onChange(place(state, label, state.ranked.indexOf(target)));
  };

  return (
    <DndContext
      sensors={sensors}
      collisionDetection={collision}
      onDragEnd={onDragEnd}
      accessibility={{ announcements, screenReaderInstructions: { draggable: texts.dnd.instructions } }}
    >
      <div className="ranking">
        <RankedList state={state} onChange={onChange} picked={picked?.label ?? null} onHandleKey={onHandleKey} />
        <Pool state={state} onChange={onChange} />
        <p className="visually-hidden" aria-live="assertive" data-testid="ranking-announcer">
          {said}
        </p>
      </div>
    </DndContext>
  );
}

interface RankedListProps extends Props {
  picked: string | null;
  onHandleKey: (label: string, e: KeyboardEvent<HTMLButtonElement>) => void;
}

function RankedList({ state, onChange, picked, onHandleKey }: RankedListProps) {
  const { setNodeRef, isOver } = useDroppable({ id: RANKED });
  const n = state.labels.length;
  return (
    <section className="ranked" aria-labelledby="ranked-heading">
      <h2 id="ranked-heading">
        {texts.rankingHeading} <span className="muted">(1 = {texts.rankingBest}, {n} = {texts.rankingWorst})</span>
      </h2>
      <SortableContext items={[...state.ranked]} strategy={verticalListSortingStrategy}>
        <ol ref={setNodeRef} className={`ranked-list${isOver ? " over" : ""}`} data-testid="ranked-list">
          {state.ranked.map((label, i) => (
            <RankedItem
              key={label}
              label={label}
              rank={i + 1}
              total={n}
              picked={picked === label}
              onKey={(e) => onHandleKey(label, e)}
              onRemove={() => onChange(unplace(state, label))}
            />
          ))}
          {Array.from({ length: n - state.ranked.length }, (_, i) => (
            <li key={`empty-${i}`} className="slot" aria-hidden="true">
              <span className="rank">{state.ranked.length + i + 1}</span>
              {i === 0 && state.ranked.length === 0 ? <span className="muted">{texts.rankedEmpty}</span> : null}
            </li>
          ))}
        </ol>
      </SortableContext>
    </section>
  );
}

interface RankedItemProps {
  label: string;
  rank: number;
  total: number;
  /** Picked up by keyboard: marked, and moved by the arrow keys. */
  picked: boolean;
  onKey: (e: KeyboardEvent<HTMLButtonElement>) => void;
  onRemove: () => void;
}

function RankedItem({ label, rank, total, picked, onKey, onRemove }: RankedItemProps) {
  const { attributes, listeners, setNodeRef, setActivatorNodeRef, transform, transition, isDragging } = useSortable({
    id: label,
  });
  return (
    <li
      ref={setNodeRef}
      className={`ranked-item${isDragging ? " dragging" : ""}${picked ? " picked" : ""}`}
      style={{ transform: CSS.Translate.toString(transform), transition }}
      data-label={label}
    >
      <span className="rank">{rank}</span>
      <button
        type="button"
        ref={setActivatorNodeRef}
        className="handle"
        {...attributes}
        {...listeners}
        onKeyDown={onKey}
        aria-pressed={picked}
        aria-label={texts.rankedItem(label, rank, total)}
        data-testid={`ranked-${label}`}
      >
        <span aria-hidden="true">⠿</span> {label}
        {picked ? <span className="picked-note">{texts.dnd.moving}</span> : null}
      </button>
      <button type="button" className="remove" onClick={onRemove} aria-label={texts.unrank(label)}>
        ×
      </button>
    </li>
  );
}

function Pool({ state, onChange }: Props) {
  const { setNodeRef, isOver } = useDroppable({ id: POOL });
  // A placed label leaves the pool; keep keyboard users where they were (the next label, or the
  // ranking once the pool is empty) instead of dropping focus to the top of the page.
  const focusIndex = useRef<number | null>(null);
  const chips = useRef(new Map<string, HTMLButtonElement>());
  const register = useCallback((label: string, el: HTMLButtonElement | null) => {
    if (el) chips.current.set(label, el);
    else chips.current.delete(label);
  }, []);
  useEffect(() => {
    const i = focusIndex.current;
    if (i === null) return;
    focusIndex.current = null;
    const label = state.unranked[Math.min(i, state.unranked.length - 1)];
    const target = label
      ? chips.current.get(label)
      : document.querySelector<HTMLElement>(`[data-testid="ranked-${state.ranked[state.ranked.length - 1]}"]`);
    target?.focus();
  }, [state]);
  return (
    <section className="pool" aria-labelledby="pool-heading">
      <h2 id="pool-heading">{texts.unrankedHeading}</h2>
      <ul ref={setNodeRef} className={`pool-list${isOver ? " over" : ""}`} data-testid="pool">
        {state.unranked.map((label, i) => (
          <PoolItem
            key={label}
            label={label}
            nextRank={state.ranked.length + 1}
            register={register}
            onPlace={() => {
              focusIndex.current = i;
              onChange(place(state, label));
            }}
          />
        ))}
        {state.unranked.length === 0 ? <li className="muted">{texts.unrankedEmpty}</li> : null}
      </ul>
    </section>
  );
}

interface PoolItemProps {
  label: string;
  nextRank: number;
  onPlace: () => void;
  register: (label: string, el: HTMLButtonElement | null) => void;
}

function PoolItem({ label, nextRank, onPlace, register }: PoolItemProps) {
  const { setNodeRef, listeners, transform, isDragging } = useDraggable({ id: label });
  return (
    <li>
      <button
        type="button"
        ref={(el) => {
          setNodeRef(el);
          register(label, el);
        }}
        className={`chip${isDragging ? " dragging" : ""}`}
        style={{ transform: CSS.Translate.toString(transform) }}
        // Only the pointer starts a drag here; Enter and Space click the button, which places
        // the label at the next free rank.
        onPointerDown={listeners?.onPointerDown as PointerEventHandler<HTMLButtonElement> | undefined}
        onClick={onPlace}
        aria-label={texts.placeLabel(label, nextRank)}
        data-testid={`pool-${label}`}
      >
        {label}
      </button>
    </li>
  );
}
