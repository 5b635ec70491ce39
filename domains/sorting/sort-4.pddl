; Four items, one per category; item_2 already sits in the wrong container, item_3 in the
; right one (so the plan differs from a demonstration that started from the table).
(define (problem sort-4)
  (:domain sorting)
  (:objects item_0 item_1 item_2 item_3 - item
            container_0 container_1 container_2 container_3 - container)
  (:init (handempty) (ontable item_0) (ontable item_1)
         (in item_2 container_0) (in item_3 container_1))
  (:goal (and (in item_0 container_2) (in item_1 container_3)
              (in item_2 container_1) (in item_3 container_1))))
